// Design parameters: model fields replaced by entries of a symbol p, before any algorithm runs.
// Pinocchio's own types do the work (SE3 actions and inertias on casadi::SX); nothing here is a
// rigid-body algorithm.
#include "bridge.hpp"

#include <array>
#include <map>
#include <stdexcept>
#include <utility>

namespace dynmanip {

namespace {

// The slot kinds; optimizer/model/design_slots.py writes them.
enum Kind {
  kJointPlacement = 0,
  kFramePlacement = 1,
  kBodyMass = 2,
  kBodyCom = 3,
  kArmature = 4,
  kBodyStretch = 5,
};

using Vector3SX = Eigen::Matrix<Scalar, 3, 1>;
using InertiaSX = pinocchio::InertiaTpl<Scalar>;
using SE3SX = pinocchio::SE3Tpl<Scalar>;
using Symmetric3SX = pinocchio::Symmetric3Tpl<Scalar>;
using Matrix3SX = Eigen::Matrix<Scalar, 3, 3>;

// A translation b + d * value, from data = (b, d).
Vector3SX affine(const std::vector<double> & data, const Scalar & value) {
  if (data.size() != 6) throw std::invalid_argument("a placement slot takes six numbers (b, d)");
  Vector3SX t;
  for (int i = 0; i < 3; ++i) t[i] = data[i] + data[3 + i] * value;
  return t;
}

void check_index(int index, std::size_t size, const char * what) {
  if (index < 0 || static_cast<std::size_t>(index) >= size)
    throw std::out_of_range(std::string(what) + " index " + std::to_string(index) + " out of range");
}

// The symmetric 3×3 matrix's lower triangle in pinocchio's order (xx, xy, yy, xz, yz, zz).
Symmetric3SX symmetric(const Matrix3SX & m) {
  return Symmetric3SX(m(0, 0), m(1, 0), m(1, 1), m(2, 0), m(2, 1), m(2, 2));
}

// One body's change: a stretch along a unit axis by a factor, a new mass, centre-of-mass entries
// (what is not set keeps its nominal value).
struct BodyChange {
  bool has_stretch = false;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  Scalar factor;
  bool has_mass = false;
  Scalar mass;
  std::array<bool, 3> has_com{};
  std::array<Scalar, 3> com;
};

// The body's inertia with the change, in this order:
// - a stretch by s along the axis a moves every mass point r to S r, S = 1 + (s - 1) a aᵀ: the
//   centre of mass goes to S c and the second moment about it, Σ = ½ tr(I) 1 − I, to S Σ S, so
//   I = tr(Σ) 1 − Σ (a rod of length l along a: I ∝ l² across it);
// - a new mass scales the rotational inertia with it (the same shape, denser or lighter);
// - centre-of-mass entries are replaced.
InertiaSX changed(const pinocchio::Inertia & nominal, const BodyChange & change) {
  const InertiaSX Y = nominal.cast<Scalar>();
  Scalar mass = Y.mass();
  Vector3SX lever = Y.lever();
  Symmetric3SX rotational = Y.inertia();
  if (change.has_stretch) {
    const Matrix3SX a = change.axis.cast<Scalar>() * change.axis.transpose().cast<Scalar>();
    const Matrix3SX S = Matrix3SX::Identity() + (change.factor - 1.0) * a;
    const Matrix3SX I = rotational.matrix();
    const Matrix3SX sigma = 0.5 * I.trace() * Matrix3SX::Identity() - I;
    const Matrix3SX stretched = S * sigma * S;
    lever = S * lever;
    const Matrix3SX R = stretched.trace() * Matrix3SX::Identity() - stretched;
    rotational = symmetric(R);
  }
  if (change.has_mass) {
    if (!(nominal.mass() > 0)) throw std::invalid_argument("a body whose mass is a parameter needs a positive nominal mass");
    rotational = Symmetric3SX(rotational.data() * (change.mass / nominal.mass()));
    mass = change.mass;
  }
  for (int c = 0; c < 3; ++c)
    if (change.has_com[c]) lever[c] = change.com[c];
  return InertiaSX(mass, lever, rotational);
}

}  // namespace

ModelSX parametric_model(const Model & model, const std::vector<Slot> & slots, const casadi::SX & p) {
  if (static_cast<casadi_int>(slots.size()) != p.size1())
    throw std::invalid_argument("one design parameter per slot");
  ModelSX out = model.cast<Scalar>();
  // Bodies by (joint, frame): frame -1 is the joint's own inertia, else a frame's body appended
  // to the joint.
  std::map<std::pair<int, int>, BodyChange> bodies;
  for (std::size_t k = 0; k < slots.size(); ++k) {
    const auto & [kind, index, data] = slots[k];
    const Scalar value = p(static_cast<casadi_int>(k));
    switch (kind) {
      case kJointPlacement:
        check_index(index, model.jointPlacements.size(), "joint");
        out.jointPlacements[index].translation() = affine(data, value);
        break;
      case kFramePlacement:
        check_index(index, model.frames.size(), "frame");
        out.frames[index].placement.translation() = affine(data, value);
        break;
      case kBodyMass:
      case kBodyCom:
      case kBodyStretch: {
        check_index(index, model.inertias.size(), "joint");
        const int frame = data.empty() ? -1 : static_cast<int>(data[0]);
        if (frame >= 0) check_index(frame, model.frames.size(), "frame");
        BodyChange & change = bodies[{index, frame}];
        if (kind == kBodyMass) {
          change.has_mass = true;
          change.mass = value;
        } else if (kind == kBodyStretch) {
          // data: (frame, axis (unit, 3), nominal length): the factor is value / nominal.
          if (data.size() != 5 || !(data[4] > 0))
            throw std::invalid_argument("a stretch slot takes (frame, axis, nominal length > 0)");
          change.has_stretch = true;
          change.axis = Eigen::Vector3d(data[1], data[2], data[3]).normalized();
          change.factor = value / data[4];
        } else {
          if (data.size() != 2) throw std::invalid_argument("a centre-of-mass slot takes (frame, axis)");
          const int axis = static_cast<int>(data[1]);
          check_index(axis, 3, "axis");
          change.has_com[axis] = true;
          change.com[axis] = value;
        }
        break;
      }
      case kArmature:
        check_index(index, static_cast<std::size_t>(model.nv), "velocity");
        if (data.size() != 1) throw std::invalid_argument("an armature slot takes its nominal value");
        out.armature[index] = data[0] * value * value;
        break;
      default:
        throw std::invalid_argument("unknown design slot kind " + std::to_string(kind));
    }
  }
  for (const auto & [key, change] : bodies) {
    const auto [joint, frame] = key;
    if (frame < 0) {
      out.inertias[joint] = changed(model.inertias[joint], change);
      continue;
    }
    // The joint's inertia less the body's nominal part plus its changed part, in the joint frame
    // (dynamic parameters add).
    const auto & body = model.frames[frame];
    const SE3SX X = body.placement.cast<Scalar>();
    const auto before = X.act(body.inertia.cast<Scalar>()).toDynamicParameters();
    const auto after = X.act(changed(body.inertia, change)).toDynamicParameters();
    const auto params = out.inertias[joint].toDynamicParameters();
    out.inertias[joint] = InertiaSX::FromDynamicParameters(params - before + after);
  }
  return out;
}

}  // namespace dynmanip
