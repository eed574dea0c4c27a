// One concern: the closed loop's right-hand side (loop.hpp; uvms_pin/simulation/loop.py, whose sequence of
// operations it follows: configuration, evaluation, task space, the law, the acceleration, the manifold).
#include "loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/math.hpp"

namespace uvms_native {

namespace {

constexpr std::int64_t PAPER = 0;

double sign(double value) { return static_cast<double>((value > 0.0) - (value < 0.0)); }

}  // namespace

Loop::Loop(Plant &plant, int end_effector_frame, const In &q_ref, Eigen::Index control_size,
           const Current *current, Actuation *actuation)
    : plant_(plant),
      current_(current),
      actuation_(actuation),
      nv_(plant.nv()),
      rotors_(2 * nv_ + control_size),
      own_(plant.model()),
      own_fluid_(plant.fluid_model()) {
  const pinocchio::Model &model = plant_.model();
  if (end_effector_frame < 0 || end_effector_frame >= static_cast<int>(model.nframes))
    throw InputError("end_effector_frame", "is not a frame of the model");
  frame_ = static_cast<pinocchio::FrameIndex>(end_effector_frame);
  if (q_ref.size() != model.nq) throw InputError("q_ref", "does not have nq entries");
  if (actuation_ != nullptr && actuation_->nv() != nv_)
    throw InputError("actuation", "is not for a robot of the plant's velocity size");
  q_ref_ = q_ref;
  q_.resize(model.nq);
  zeta_.resize(nv_);
  d_difference_ = Eigen::MatrixXd::Zero(nv_, nv_);  // dDifference writes the joints' diagonal blocks only
  full_task_.J = RowMatrixX::Zero(12, nv_);
  frame_jacobian_ = Matrix6x::Zero(6, nv_);
}

void Loop::configuration(const double *delta, VectorX &q) const {
  pinocchio::integrate(plant_.model(), q_ref_, Eigen::Map<const VectorX>(delta, nv_), q);
}

void Loop::rebase(double *y) {
  configuration(y, q_);
  q_ref_ = q_;
  std::fill(y, y + nv_, 0.0);
}

void Loop::poses(const In &q, Vector6 &eta, Vector6 &p_e) {
  const pinocchio::Model &model = plant_.model();
  pinocchio::forwardKinematics(model, own_, q);
  const pinocchio::SE3 &placement = pinocchio::updateFramePlacement(model, own_, frame_);
  const Matrix3 rotation = vehicle_rotation(q);
  eta << q.head<3>(), pinocchio::rpy::matrixToRpy(rotation);
  p_e << placement.translation(), pinocchio::rpy::matrixToRpy(placement.rotation());
}

const VectorX &Loop::gravity(const In &q) {
  // Terms.g: Pinocchio's generalized gravity of the dry model plus that of the displaced fluid (the buoyancy)
  dry_gravity_ = pinocchio::computeGeneralizedGravity(plant_.model(), own_, q);
  gravity_ = dry_gravity_ + pinocchio::computeGeneralizedGravity(plant_.fluid_model(), own_fluid_, q);
  return gravity_;
}

void Loop::prepare(double t, const In &q, const In &zeta, bool weightless, Terms terms) {
  if (current_ == nullptr)
    plant_.prepare(q, zeta, nullptr, weightless, terms);
  else
    plant_.prepare(q, zeta, *current_, t, weightless, terms);
}

const VectorX &Loop::actuate(const VectorX &tau, double t, const In &q, const In &zeta, const double *rotors) {
  if (actuation_ == nullptr) return tau;
  // ClosedLoop.actuate: the fins' flow, the law's force allocated and commanded, then what the rotors and
  // fins deliver
  const Eigen::Map<const VectorX> states(rotors, rotor_size());
  if (actuation_->n_fins()) actuation_->fin_flow(t, q, zeta, current_, flow_);
  actuation_->command(tau, states, flow_, command_);
  actuation_->respond(states, command_, flow_, response_);
  return response_.tau;
}

void Loop::manifold_rates(const In &q, const In &zeta, double *dy) {
  pinocchio::dDifference(plant_.model(), q_ref_, q, d_difference_, pinocchio::ARG1);
  Eigen::Map<VectorX>(dy, nv_).noalias() = d_difference_ * zeta;
  if (actuation_ != nullptr) Eigen::Map<VectorX>(dy + rotors_, rotor_size()) = response_.rate;
}

ClosedLoop::ClosedLoop(Plant &plant, RegionLaw law, int end_effector_frame, const In &q_ref, Plant *compensator,
                       const Current *current, Actuation *actuation)
    : Loop(plant, end_effector_frame, q_ref, law.integral ? 12 : 0, current, actuation),
      compensator_(compensator),
      law_(std::move(law)) {
  const pinocchio::Model &model = plant_.model();
  if (law_.damping.size() != nv_) throw InputError("damping", "does not have nv entries");
  if (compensator_ != nullptr && (compensator_->nq() != model.nq || compensator_->nv() != nv_))
    throw InputError("compensator", "does not have the plant's configuration and velocity sizes");
  const JointBand &box = law_.box;
  const std::size_t bands = box.q_index.size();
  for (const auto *size : {&box.center, &box.half_width, &box.lower, &box.upper})
    if (size->size() != bands) throw InputError("joint_box", "needs one entry of each array per band");
  if (box.v_index.size() != bands || box.two_sided.size() != bands)
    throw InputError("joint_box", "needs one entry of each array per band");
  for (std::size_t i = 0; i < bands; ++i)
    if (box.q_index[i] < 7 || box.q_index[i] >= model.nq || box.v_index[i] < 6 || box.v_index[i] >= nv_)
      throw InputError("joint_box", "has a joint index outside the arm's");
  tau_.resize(nv_);
  compensation_ = VectorX::Zero(nv_);
  box_force_ = VectorX::Zero(nv_);
  pull_.resize(nv_);
  task_.J = RowMatrixX::Zero(12, nv_);
  const std::size_t objectives = law_.vehicle.d.size() + law_.end_effector.d.size();
  values_.resize(objectives);
  potentials_.resize(objectives);
}

double ClosedLoop::joint_potential(const In &q, VectorX &force, std::vector<double> *parts) const {
  // JointBox.evaluate: P_i = k/2 max(0, s^2 - h^2)^2 (paper shape, two-sided) or k/2 e^2 (otherwise)
  const JointBand &box = law_.box;
  double total = 0.0;
  for (std::size_t i = 0; i < box.q_index.size(); ++i) {
    const double position = q[box.q_index[i]], s = position - box.center[i];
    const double e = std::max(0.0, std::max(box.lower[i] - position, position - box.upper[i]));
    double part, gradient;
    if (box.shape == PAPER && box.two_sided[i]) {
      const double f = std::max(0.0, s * s - box.half_width[i] * box.half_width[i]);
      part = 0.5 * box.gain * f * f;
      gradient = 2.0 * box.gain * f * s;
    } else {
      part = 0.5 * box.gain * e * e;
      gradient = box.gain * e * sign(s);
    }
    total += part;
    force[box.v_index[i]] += gradient;
    if (parts != nullptr) parts->push_back(part);
  }
  return total;
}

void ClosedLoop::torque(const In &q, const In &zeta, const double *z, const TaskSpace &task, VectorX &tau,
                        Vector12 &gradient) {
  // RegionController.torque: tau = g_c - J^T (grad P + clip(z)) - K_v zeta, less the joint box's dP_J/dq
  gradient = region_gradient(task.eta, task.p_e, law_.vehicle, law_.end_effector);
  Vector12 pull = gradient;
  if (z != nullptr)
    for (int i = 0; i < 12; ++i) pull[i] += std::clamp(z[i], -law_.integral_limit, law_.integral_limit);
  if (!law_.compensate || cancels())
    compensation_.setZero();
  else if (compensator_ != nullptr)
    compensation_ = compensator_->gravity(q);
  else
    compensation_ = gravity(q);
  region_law(zeta, task.J, pull, law_.damping, compensation_, tau);
  if (law_.joint_box) {
    box_force_.setZero();
    joint_potential(q, box_force_, nullptr);
    tau -= box_force_;
  }
}

void ClosedLoop::rhs(double t, const double *y, double *dy) {
  ++n_rhs;
  const Eigen::Index n = size();
  configuration(y, q_);
  zeta_ = Eigen::Map<const VectorX>(y + nv_, nv_);
  try {
    prepare(t, q_, zeta_, cancels());
  } catch (const InputError &) {  // a trial stage's state that is no state: the step is rejected
    std::fill(dy, dy + n, std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const double *z = law_.integral ? y + 2 * nv_ : nullptr;
  task_space(plant_.model(), plant_.data(), frame_, q_, law_.attitude, frame_jacobian_, task_);
  torque(q_, zeta_, z, task_, tau_, gradient_);
  Eigen::Map<VectorX>(dy + nv_, nv_) = plant_.accelerate(actuate(tau_, t, q_, zeta_, y + rotors_));
  manifold_rates(q_, zeta_, dy);
  if (z == nullptr) return;
  // RegionController.state_rate: z_dot = Gamma grad P, zero where |z_i| is at its bound and would grow
  for (int i = 0; i < 12; ++i) {
    const double rate = law_.integral_gain[i] * gradient_[i];
    dy[2 * nv_ + i] = (std::abs(z[i]) >= law_.integral_limit && rate * z[i] > 0.0) ? 0.0 : rate;
  }
}

}  // namespace uvms_native
