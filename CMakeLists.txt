cmake_minimum_required(VERSION 3.18)
project(dynmanip_bridge LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# The symbolic code runs once per model: compile time matters more than run time.
set(CMAKE_CXX_FLAGS_RELEASE "-O1")

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)

# The build environment's casadi and pin wheels (scikit-build-core puts the target venv first on
# CMAKE_PREFIX_PATH, so they are located through the interpreter, not find_package).
execute_process(
  COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/locate_deps.py"
  OUTPUT_VARIABLE DEPS RESULT_VARIABLE DEPS_RESULT)
if(NOT DEPS_RESULT EQUAL 0)
  message(FATAL_ERROR "could not locate the casadi and pin wheels")
endif()
list(GET DEPS 0 CASADI_DIR)
list(GET DEPS 1 PINOCCHIO_PREFIX)
message(STATUS "casadi: ${CASADI_DIR}; pinocchio: ${PINOCCHIO_PREFIX}")

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

find_library(CASADI_LIB casadi PATHS "${CASADI_DIR}" NO_DEFAULT_PATH REQUIRED)
find_library(PINOCCHIO_LIB pinocchio_default PATHS "${PINOCCHIO_PREFIX}/lib" NO_DEFAULT_PATH
             REQUIRED)
find_library(BOOST_SERIALIZATION_LIB boost_serialization PATHS "${PINOCCHIO_PREFIX}/lib"
             NO_DEFAULT_PATH REQUIRED)

# Compiling pinocchio on casadi::SX takes GBs per process: at most two at once.
set_property(GLOBAL PROPERTY JOB_POOLS heavy=2)
set(CMAKE_JOB_POOL_COMPILE heavy)

nanobind_add_module(_bridge NB_STATIC
  src/bridge/module.cpp src/bridge/dynamics.cpp src/bridge/kinematics.cpp
  src/bridge/design.cpp)
target_include_directories(_bridge SYSTEM PRIVATE
  "${CASADI_DIR}/include" "${CASADI_DIR}/include/eigen3" "${PINOCCHIO_PREFIX}/include")
target_compile_definitions(_bridge PRIVATE
  CASADI_WITH_THREAD CASADI_WITH_THREADSAFE_SYMBOLICS CASADI_SNPRINTF=snprintf
  BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)
target_link_libraries(_bridge PRIVATE "${CASADI_LIB}" "${PINOCCHIO_LIB}" "${BOOST_SERIALIZATION_LIB}")
set_target_properties(_bridge PROPERTIES
  BUILD_RPATH "${CASADI_DIR};${PINOCCHIO_PREFIX}/lib"
  INSTALL_RPATH "$ORIGIN/../../casadi;$ORIGIN/../../cmeel.prefix/lib")
install(TARGETS _bridge LIBRARY DESTINATION optimizer/model)

# The friction polytopes' LPs and projections (a certified dense simplex): one light module.
nanobind_add_module(_lp NB_STATIC src/lp/module.cpp)
# reentrant qhull, from the cmeel wheel that pin brings (through coal), found as the bridge's libs
find_library(QHULL_R_SHARED qhull_r PATHS "${PINOCCHIO_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
target_include_directories(_lp SYSTEM PRIVATE "${PINOCCHIO_PREFIX}/include")
target_link_libraries(_lp PRIVATE "${QHULL_R_SHARED}")
target_compile_options(_lp PRIVATE -O3)  # small and hot: unlike the bridge, worth optimising
set_target_properties(_lp PROPERTIES
  BUILD_RPATH "${PINOCCHIO_PREFIX}/lib" INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib")
set_target_properties(_lp PROPERTIES JOB_POOL_COMPILE "")
install(TARGETS _lp LIBRARY DESTINATION optimizer/dynamics)
