// Pinocchio algorithms evaluated on casadi::SX, wrapped as casadi Functions.
#pragma once

// casadi support must be declared before any other pinocchio header.
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/multibody.hpp>

#include <string>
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

// dynamics.cpp: eq 1 quantities.
casadi::Function mass_matrix(const ModelSX & model);          // M(q), symmetrised (crba)
casadi::Function inverse_mass_matrix(const ModelSX & model);  // M^-1(q) (computeMinverse)
casadi::Function nonlinear_effects(const ModelSX & model);    // h(q, v)

// kinematics.cpp: points of interest and configuration-space operations.
casadi::Function frame_kinematics(const ModelSX & model, pinocchio::FrameIndex frame);
casadi::Function com_kinematics(const ModelSX & model);
casadi::Function integrate(const ModelSX & model);
casadi::Function difference(const ModelSX & model);

}  // namespace dynmanip
