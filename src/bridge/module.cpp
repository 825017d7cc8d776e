// Python entry point: builds the symbolic functions of one model and saves them to a folder.
#include "bridge.hpp"

#include <casadi/config.h>
#include <pinocchio/serialization.hpp>

#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>

namespace nb = nanobind;

namespace dynmanip {

VectorSX to_eigen(const casadi::SX & x) {
  VectorSX out(x.size1());
  for (casadi_int i = 0; i < x.size1(); ++i) out[i] = x(i);
  return out;
}

casadi::Dict function_options() { return casadi::Dict{{"cse", true}}; }

casadi::Function make_function(
  const std::string & name, std::vector<casadi::SX> inputs, std::vector<std::string> names,
  const casadi::SX & p, const std::vector<casadi::SX> & outputs,
  const std::vector<std::string> & output_names) {
  if (p.size1() > 0) {
    inputs.push_back(p);
    names.push_back("p");
  }
  return casadi::Function(name, inputs, outputs, names, output_names, function_options());
}

namespace {

void save(const casadi::Function & f, const std::string & directory, const std::string & name) {
  f.save(directory + "/" + name + ".casadi");
}

// Builds (when `core`) M, M^-1, h, CoM, integrate, difference, and one function per frame. With
// design slots, every function but integrate and difference takes their values p as a last input.
void build(
  const std::string & serialized_model, bool core, const std::vector<std::size_t> & frames,
  const std::string & directory, const std::vector<Slot> & slots) {
  Model model;
  model.loadFromString(serialized_model);
  for (std::size_t frame : frames)
    if (frame >= model.frames.size())
      throw std::out_of_range("frame index " + std::to_string(frame) + " is not in the model");
  const casadi::SX p = casadi::SX::sym("p", static_cast<casadi_int>(slots.size()));
  const ModelSX model_sx = parametric_model(model, slots, p);
  if (core) {
    save(mass_matrix(model_sx, p), directory, "M");
    save(inverse_mass_matrix(model_sx, p), directory, "Minv");
    save(nonlinear_effects(model_sx, p), directory, "h");
    save(com_kinematics(model_sx, p), directory, "com");
    save(integrate(model_sx), directory, "integrate");
    save(difference(model_sx), directory, "difference");
  }
  for (std::size_t frame : frames)
    save(frame_kinematics(model_sx, frame, p), directory, "frame_" + std::to_string(frame));
}

}  // namespace
}  // namespace dynmanip

NB_MODULE(_bridge, m) {
  m.doc() = "Pinocchio algorithms on casadi::SX, saved as casadi Functions.";
  // The build takes seconds to minutes and touches no Python object: other threads (a server's
  // event loop, its other clients) run while it does.
  m.def("build", &dynmanip::build, nb::arg("serialized_model"), nb::arg("core"), nb::arg("frames"),
        nb::arg("directory"), nb::arg("slots") = std::vector<dynmanip::Slot>{},
        nb::call_guard<nb::gil_scoped_release>(),
        "Build the symbolic functions of a serialized pinocchio model into a folder.");
  m.attr("casadi_version") = CASADI_VERSION_STRING;
  m.attr("pinocchio_version") = PINOCCHIO_VERSION;
}
