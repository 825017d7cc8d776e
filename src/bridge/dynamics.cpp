#include "bridge.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace dynmanip {

casadi::Function mass_matrix(const ModelSX & model) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  DataSX data(model);
  pinocchio::crba(model, data, to_eigen(q));
  data.M.triangularView<Eigen::StrictlyLower>() =
    data.M.transpose().triangularView<Eigen::StrictlyLower>();
  return casadi::Function("M", {q}, {to_casadi(data.M)}, {"q"}, {"M"}, function_options());
}

casadi::Function inverse_mass_matrix(const ModelSX & model) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  DataSX data(model);
  pinocchio::computeMinverse(model, data, to_eigen(q));
  data.Minv.triangularView<Eigen::StrictlyLower>() =
    data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
  return casadi::Function(
    "Minv", {q}, {to_casadi(data.Minv)}, {"q"}, {"Minv"}, function_options());
}

casadi::Function nonlinear_effects(const ModelSX & model) {
  casadi::SX q = casadi::SX::sym("q", model.nq);
  casadi::SX v = casadi::SX::sym("v", model.nv);
  DataSX data(model);
  pinocchio::nonLinearEffects(model, data, to_eigen(q), to_eigen(v));
  return casadi::Function(
    "h", {q, v}, {to_casadi(data.nle)}, {"q", "v"}, {"h"}, function_options());
}

}  // namespace dynmanip
