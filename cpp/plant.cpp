// One concern: the rigid-body passes (Pinocchio's CRBA, RNEA, Jacobians, gravity), the state checks and
// the Cholesky solve of eq. (6). The fluid's share is fluid.cpp's.
#include <cmath>
#include <utility>

#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "currents.hpp"
#include "plant.hpp"

namespace uvms_native {

namespace {

void check_size(const In &value, long size, const char *field) {
  if (value.size() != size)
    throw InputError(field, "has " + std::to_string(value.size()) + " entries; expected " + std::to_string(size));
}

void check_finite(const In &value, const char *field) {
  if (!value.allFinite()) throw InputError(field, "has a NaN or infinite entry");
}

}  // namespace

Plant::Plant(const std::string &model_bytes, const std::string &fluid_model_bytes, std::vector<int> joints,
             FluidModel fluid, double quaternion_tolerance, double position_limit)
    : model_(model_from_binary(model_bytes)),
      fluid_model_(model_from_binary(fluid_model_bytes)),
      data_(model_),
      fluid_data_(fluid_model_),
      joints_(std::move(joints)),
      fluid_(std::move(fluid)),
      quaternion_tolerance_(quaternion_tolerance),
      position_limit_(position_limit) {
  const std::size_t blocks = joints_.size(), bodies = fluid_.body_block.size();
  if (fluid_model_.nq != model_.nq || fluid_model_.nv != model_.nv)
    throw InputError("fluid_model", "does not have the configuration and velocity sizes of the model");
  if (blocks == 0 || joints_[0] != 1) throw InputError("joints", "must start with the free-flyer root, joint 1");
  for (int joint : joints_)
    if (joint < 1 || joint >= model_.njoints) throw InputError("joints", "has a joint id outside the model");
  if (fluid_.block_added_mass.size() != blocks) throw InputError("block_added_mass", "needs one matrix per joint");
  for (const auto *size : {&fluid_.body_transform, &fluid_.body_added_mass, &fluid_.body_linear_damping})
    if (size->size() != bodies) throw InputError("fluid", "needs one matrix of each kind per body");
  if (fluid_.body_quadratic_damping.size() != bodies || fluid_.body_displaced_mass.size() != bodies ||
      fluid_.body_buoyancy_centre.size() != bodies)
    throw InputError("fluid", "needs one entry of each kind per body");
  for (std::int64_t block : fluid_.body_block)
    if (block < 0 || block >= static_cast<std::int64_t>(blocks)) throw InputError("body_block", "names no block");
  const Eigen::Index nv = model_.nv;
  blocks_.jacobians.assign(blocks, Matrix6x::Zero(6, nv));
  blocks_.twists.assign(blocks, Vector6::Zero());
  blocks_.biases.assign(blocks, Vector6::Zero());
  blocks_.wrenches.assign(blocks, Vector6::Zero());
  blocks_.rotations.assign(blocks, Matrix3::Identity());
  blocks_.inertia_jacobian.resize(6, nv);
  // block 0 is the free-flyer root, whose LOCAL Jacobian is [I 0]: constant, zero rate (uvms_pin/robot.py)
  blocks_.jacobians[0].leftCols<6>().setIdentity();
  blocks_.support.resize(blocks);
  for (std::size_t k = 0; k < blocks; ++k)
    for (auto joint : model_.supports[static_cast<std::size_t>(joints_[k])])
      for (int c = 0; joint > 0 && c < model_.nvs[joint]; ++c) blocks_.support[k].push_back(model_.idx_vs[joint] + c);
  mass_.resize(nv, nv);
  factor_.resize(nv, nv);
  solution_.resize(nv);
  force_.resize(nv);
  residual_.resize(nv);
  zero_ = VectorX::Zero(nv);
  // X_b = [E, -E [p]x; 0, E] is the motion transform of joint frame -> h, with E = R^T, R and p h's rotation
  // and origin in the joint frame (Featherstone's form, pinocchio::SE3::toActionMatrix of h's placement
  // inverted): so [p]x = -E^T (X_b's top-right block)
  for (const Matrix6 &X : fluid_.body_transform) {
    const Matrix3 skew = -X.topLeftCorner<3, 3>().transpose() * X.topRightCorner<3, 3>();
    body_origin_.emplace_back(skew(2, 1), skew(0, 2), skew(1, 0));
  }
  centres_.resize(bodies);
  frame_jacobian_.setZero(6, nv);
  task_.J.setZero(12, nv);
}

void Plant::check_state(const In &q, const In *zeta, const In *tau) const {
  check_size(q, model_.nq, "q");
  check_finite(q, "q");
  if (std::abs(q[0]) > position_limit_ || std::abs(q[1]) > position_limit_ || std::abs(q[2]) > position_limit_)
    throw InputError("q", "puts the vehicle beyond the position limit");
  if (std::abs(q.segment<4>(3).squaredNorm() - 1.0) > quaternion_tolerance_)
    throw InputError("q", "has a quaternion q[3:7] that is not of unit norm");
  for (const auto &[value, field] : {std::pair{zeta, "zeta"}, std::pair{tau, "tau"}}) {
    if (value == nullptr) continue;
    check_size(*value, model_.nv, field);
    check_finite(*value, field);
  }
}

void Plant::check_flow_rows(long velocity, long time_rate, long gradient) const {
  const long m = n_bodies();
  if (velocity != m || time_rate != m || gradient != m)
    throw InputError("flow", "needs one row per hydrodynamic body in velocity, time_rate and gradient");
}

// The dynamics do not depend on where the vehicle is (velocities in the body frame, uniform gravity), but
// Pinocchio's earth-frame algebra loses |p| eps of their precision at a distance |p| (uvms_pin/kernels/
// checks.py). So the passes run with the vehicle moved to the earth origin; only the body centres, where a
// current is read, are moved back (place_bodies).
const In Plant::at_origin(const In &q) {
  origin_q_ = q;
  origin_q_.head<3>().setZero();
  position_ = q.head<3>();
  return In(origin_q_);
}

void Plant::rigid_terms(const In &given_q, const In &zeta, Terms terms) {
  const In q = at_origin(given_q);
  // CRBA in the WORLD convention also leaves the placements and the WORLD Jacobians, and RNEA each joint's
  // acceleration with gravity (a_gf): two passes for M, n, the Jacobians and their rates (without M, the
  // forward pass of computeJointJacobians leaves the same placements and Jacobians)
  if (terms == Terms::forces) {
    pinocchio::computeJointJacobians(model_, data_, q);
  } else {
    pinocchio::crba(model_, data_, q, pinocchio::Convention::WORLD);
    mass_ = data_.M.selfadjointView<Eigen::Upper>();  // CRBA fills the upper triangle
  }
  force_ = pinocchio::rnea(model_, data_, q, zeta, In(zero_));
  const pinocchio::Motion &gravity = model_.gravity;
  // Each block's LOCAL Jacobian (getJointJacobian's: the WORLD columns that move it, in its frame) and
  // bias acceleration Jdot_k zeta: RNEA's a_gf at zero acceleration less gravity, in the joint frame (the
  // LOCAL rate of getJointJacobianTimeVariation times zeta, which the Python path uses)
  for (std::size_t k = 1; k < joints_.size(); ++k) {
    const std::size_t joint = static_cast<std::size_t>(joints_[k]);
    const pinocchio::SE3 &joint_to_earth = data_.oMi[joint];
    const Matrix3 to_joint = joint_to_earth.rotation().transpose();
    const Vector3 &origin = joint_to_earth.translation();
    for (Eigen::Index c : blocks_.support[k]) {
      const auto column = data_.J.col(c);
      auto local = blocks_.jacobians[k].col(c);
      local.head<3>().noalias() = to_joint * (column.head<3>() - origin.cross(column.tail<3>()));
      local.tail<3>().noalias() = to_joint * column.tail<3>();
    }
    blocks_.biases[k] = (data_.a_gf[joint] + joint_to_earth.actInv(gravity)).toVector();
  }
  for (std::size_t k = 0; k < joints_.size(); ++k) {
    blocks_.rotations[k] = data_.oMi[static_cast<std::size_t>(joints_[k])].rotation();
    blocks_.twists[k].setZero();
    for (Eigen::Index c : blocks_.support[k]) blocks_.twists[k].noalias() += blocks_.jacobians[k].col(c) * zeta[c];
  }
}

void Plant::place_bodies() {
  for (std::size_t b = 0; b < centres_.size(); ++b) {
    const auto joint = static_cast<std::size_t>(joints_[static_cast<std::size_t>(fluid_.body_block[b])]);
    centres_[b] = data_.oMi[joint].act(body_origin_[b]) + position_;
  }
}

FlowView Plant::current_rows(const Current &current, double t) {
  if (!std::isfinite(t)) throw InputError("t", "is not a finite time");
  place_bodies();
  current.rows(t, centres_, rows_);
  return rows_.view();
}

void Plant::all_terms(const In &q, const In &zeta, const Current &current, double t) {
  rigid_terms(q, zeta);
  const FlowView flow = current_rows(current, t);
  add_fluid_terms(fluid_, blocks_, fluid_model_.gravity.linear(), &flow, &mass_, force_);
}

void Plant::all_terms(const In &q, const In &zeta, const FlowView *flow) {
  rigid_terms(q, zeta);
  // the buoyancy is the fluid model's gravity (uvms_pin/hydrodynamics/model.py), applied body by body with
  // the fluid's other forces rather than by a second pass over the tree
  add_fluid_terms(fluid_, blocks_, fluid_model_.gravity.linear(), flow, &mass_, force_);
}

const VectorX &Plant::forward_dynamics(const In &q, const In &zeta, const In &tau, const FlowView *flow) {
  check_state(q, &zeta, &tau);
  all_terms(q, zeta, flow);
  return accelerate(tau);
}

Vector3 Plant::buoyancy(bool weightless) const {
  return weightless ? Vector3::Zero() : Vector3(fluid_model_.gravity.linear());
}

void Plant::weighed_terms(const In &q, const In &zeta, bool weightless, Terms terms) {
  if (!weightless) {
    rigid_terms(q, zeta, terms);
    return;
  }
  const pinocchio::Motion gravity = model_.gravity;
  model_.gravity.setZero();
  rigid_terms(q, zeta, terms);
  model_.gravity = gravity;
}

void Plant::prepare(const In &q, const In &zeta, const FlowView *flow, bool weightless, Terms terms) {
  check_state(q, &zeta, nullptr);
  weighed_terms(q, zeta, weightless, terms);
  add_fluid_terms(fluid_, blocks_, buoyancy(weightless), flow, terms == Terms::forces ? nullptr : &mass_, force_);
}

void Plant::prepare(const In &q, const In &zeta, const Current &current, double t, bool weightless, Terms terms) {
  check_state(q, &zeta, nullptr);
  weighed_terms(q, zeta, weightless, terms);
  const FlowView flow = current_rows(current, t);
  add_fluid_terms(fluid_, blocks_, buoyancy(weightless), &flow, terms == Terms::forces ? nullptr : &mass_, force_);
}

double Plant::kinetic_energy() const {
  // zeta^T M zeta = sum_i v_i^T I_i v_i over the rigid bodies (RNEA's LOCAL velocities, as Pinocchio's
  // computeKineticEnergy sums them) plus sum_k V_k^T M_A,k V_k over the blocks (V_k = J_k zeta: M's added share)
  double twice = 0.0;
  for (pinocchio::JointIndex i = 1; i < static_cast<pinocchio::JointIndex>(model_.njoints); ++i)
    twice += model_.inertias[i].vtiv(data_.v[i]);
  for (std::size_t k = 0; k < blocks_.twists.size(); ++k)
    twice += blocks_.twists[k].dot(fluid_.block_added_mass[k] * blocks_.twists[k]);
  return 0.5 * twice;
}

const VectorX &Plant::forward_dynamics(const In &q, const In &zeta, const In &tau, const Current &current,
                                       double t) {
  check_state(q, &zeta, &tau);
  all_terms(q, zeta, current, t);
  return accelerate(tau);
}

const VectorX &Plant::accelerate(const In &tau) {
  residual_ = tau - force_;
  if (!cholesky_solve(mass_, factor_, residual_, solution_)) throw InputError("M(q)", "is not positive definite");
  if (!solution_.allFinite()) throw InputError("result", "would not be finite");
  return solution_;
}

const RowMatrixX &Plant::mass_matrix(const In &q) {
  check_state(q, nullptr, nullptr);
  all_terms(q, In(zero_), nullptr);
  if (!mass_.allFinite()) throw InputError("result", "would not be finite");
  return mass_;
}

const VectorX &Plant::bias_forces(const In &q, const In &zeta, const FlowView *flow) {
  check_state(q, &zeta, nullptr);
  all_terms(q, zeta, flow);
  if (!force_.allFinite()) throw InputError("result", "would not be finite");
  return force_;
}

const VectorX &Plant::bias_forces(const In &q, const In &zeta, const Current &current, double t) {
  check_state(q, &zeta, nullptr);
  all_terms(q, zeta, current, t);
  if (!force_.allFinite()) throw InputError("result", "would not be finite");
  return force_;
}

const std::vector<Vector3> &Plant::body_centres(const In &q) {
  check_state(q, nullptr, nullptr);
  rigid_terms(q, In(zero_));
  place_bodies();
  return centres_;
}

VectorX Plant::gravity(const In &q) {
  check_state(q, nullptr, nullptr);
  const In q0 = at_origin(q);
  VectorX g = pinocchio::computeGeneralizedGravity(model_, data_, q0);
  return g + pinocchio::computeGeneralizedGravity(fluid_model_, fluid_data_, q0);
}

}  // namespace uvms_native
