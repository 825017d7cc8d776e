// Pinocchio algorithms evaluated on casadi::SX, wrapped as casadi Functions.
#pragma once

// casadi support must be declared before any other pinocchio header.
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/multibody.hpp>

#include <string>
#include <tuple>
#include <vector>

namespace dynmanip {

using Scalar = casadi::SX;
using Model = pinocchio::Model;
using ModelSX = pinocchio::ModelTpl<Scalar>;
using DataSX = pinocchio::DataTpl<Scalar>;
using VectorSX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

// Conversions between a casadi column symbol and an Eigen vector of SX scalars.
VectorSX to_eigen(const casadi::SX & x);

template<typename Derived>
casadi::SX to_casadi(const Eigen::MatrixBase<Derived> & m) {
  casadi::SX out = casadi::SX::zeros(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      out(i, j) = m(i, j);
  return out;
}

casadi::Dict function_options();

// A Function of `inputs` (named `names`), plus the design parameters `p` when there are any.
casadi::Function make_function(
  const std::string & name, std::vector<casadi::SX> inputs, std::vector<std::string> names,
  const casadi::SX & p, const std::vector<casadi::SX> & outputs,
  const std::vector<std::string> & output_names);

// design.cpp: the model with design parameters p substituted into its fields. A slot is
// (kind, index, data); see optimizer/model/design_slots.py for the kinds.
using Slot = std::tuple<int, int, std::vector<double>>;
ModelSX parametric_model(const Model & model, const std::vector<Slot> & slots, const casadi::SX & p);

// dynamics.cpp: eq 1 quantities.
// Each takes the design parameters p as a last input when p has any entries.
casadi::Function mass_matrix(const ModelSX & model, const casadi::SX & p);  // M(q), crba
casadi::Function inverse_mass_matrix(const ModelSX & model, const casadi::SX & p);  // M^-1(q)
casadi::Function nonlinear_effects(const ModelSX & model, const casadi::SX & p);  // h(q, v)

// kinematics.cpp: points of interest and configuration-space operations.
casadi::Function frame_kinematics(
  const ModelSX & model, pinocchio::FrameIndex frame, const casadi::SX & p);
casadi::Function com_kinematics(const ModelSX & model, const casadi::SX & p);
casadi::Function integrate(const ModelSX & model);
casadi::Function difference(const ModelSX & model);

}  // namespace dynmanip
