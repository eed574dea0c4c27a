// One concern: pipeline.py's Actuation (actuation.hpp), from a generalized force to the commands, and from
// the rotor and fin states and commands to what the thrusters and fins deliver.
#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/SVD>

#include "actuation.hpp"

namespace uvms_native {

namespace {

// pipeline._effective: `matrix` without its directions of singular value below `fraction` of the largest
void effective(const Matrix6x &matrix, double fraction, Matrix6x &out) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(matrix, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VectorX &singular = svd.singularValues();
  const VectorX kept = (singular.array() < fraction * singular[0]).select(0.0, singular);
  out.noalias() = svd.matrixU() * kept.asDiagonal() * svd.matrixV().transpose();
}

}  // namespace

Actuation::Actuation(std::vector<ThrusterChain> thrusters, std::shared_ptr<Allocator> allocator, Matrix6x matrix,
                     VectorX effort_limits, std::vector<FinModel> fins, FinAllocationConstants constants,
                     Matrix6 off_thrusters)
    : thrusters_(std::move(thrusters)), allocator_(std::move(allocator)), matrix_(std::move(matrix)),
      effort_limits_(std::move(effort_limits)), fins_(std::move(fins)), constants_(constants),
      off_thrusters_(off_thrusters) {
  const long m = static_cast<long>(thrusters_.size());
  if (m == 0 || !allocator_ || allocator_->size() != m || matrix_.cols() != m)
    throw InputError("allocator", "must be an allocator for the actuation's thrusters");
  for (const ThrusterChain &thruster : thrusters_) {
    offsets_.push_back(thruster.rotor.state_size() ? state_size_ : -1);
    state_size_ += thruster.rotor.state_size();
  }
  rotor_size_ = state_size_;
  for (const FinModel &fin : fins_) {
    offsets_.push_back(fin.dynamics.state_size() ? state_size_ : -1);
    state_size_ += fin.dynamics.state_size();
  }
}

void Actuation::check(const In &values, long size, const char *field) const {
  if (values.size() != size) throw InputError(field, "has the wrong size");
  if (!values.allFinite()) throw InputError(field, "is not finite");
}

void Actuation::command(const In &tau, const In &state, const FinFlow &flow, Command &out) {
  check(tau, nv(), "tau");
  if (fins_.empty()) {
    allocator_->allocate(tau.head<6>(), out);
  } else {
    check(state, state_size_, "state");
    allocate_with_fins(tau.head<6>(), state, flow, out);
  }
  const long m = n_thrusters(), k = n_fins();
  out.commands.resize(m);
  for (long i = 0; i < m; ++i) out.commands[i] = thrusters_[i].command_for(out.thrusts[i]);
  out.fin_commands.resize(k);
  for (long i = 0; i < k; ++i) out.fin_commands[i] = fins_[i].command_for(out.thrusts[m + i]);
  out.joint_torques = tau.tail(effort_limits_.size()).cwiseMax(-effort_limits_).cwiseMin(effort_limits_);
  out.tau.resize(nv());
  out.tau << out.realised_wrench, out.joint_torques;
  out.unrealised = tau - out.tau;
}

void Actuation::allocate_with_fins(const Vector6 &wrench, const In &state, const FinFlow &flow, Command &out) {
  const long m = n_thrusters(), k = n_fins();
  if (flow.velocity.cols() != k) throw InputError("flow", "needs one velocity per fin");
  // the angles the allocation is linearised about: the states (0 for a ZeroOrder fin), within the limits
  angles_.resize(k);
  for (long i = 0; i < k; ++i) {
    const int at = offsets_[m + i];
    angles_[i] = std::min(std::max(at < 0 ? 0.0 : state[at], fins_[i].lower), fins_[i].upper);
  }
  fin_effectiveness(angles_, flow, fin_columns_);
  const Vector6 now = fin_wrench(angles_, flow);
  fin_allocation_ranges(angles_, flow, ranges_lower_, ranges_upper_);
  // each fin's change of angle in units of the force it makes per radian (pipeline.py's module docstring)
  per_unit_.resize(k);
  for (long i = 0; i < k; ++i) per_unit_[i] = 1.0 / std::max(fin_columns_.col(i).norm(), constants_.column_floor);
  scaled_fins_.noalias() = fin_columns_ * per_unit_.asDiagonal();
  scaled_matrix_.resize(6, m + k);
  scaled_matrix_ << matrix_, scaled_fins_;
  // the allocator sees the fins' columns off the pushing thrusters' (pipeline.py's module docstring)
  allocated_.resize(6, m + k);
  allocated_ << matrix_, off_thrusters_ * scaled_fins_;
  effective(allocated_, constants_.effective_rank, effective_);
  lower_.resize(m + k);
  upper_.resize(m + k);
  for (long i = 0; i < m; ++i) {
    lower_[i] = thrusters_[i].range_min;
    upper_[i] = thrusters_[i].range_max;
  }
  for (long i = 0; i < k; ++i) {
    lower_[m + i] = (ranges_lower_[i] - angles_[i]) / per_unit_[i];
    upper_[m + i] = (ranges_upper_[i] - angles_[i]) / per_unit_[i];
  }
  allocator_->set_matrix(effective_, lower_, upper_, constants_);
  allocator_->allocate(wrench - now, scaled_);
  // what the allocated actuators give on the whole linearisation (the left-out directions included)
  out.realised_wrench.noalias() = scaled_matrix_ * scaled_.thrusts;
  out.realised_wrench += now;
  out.unrealised_wrench = wrench - out.realised_wrench;
  out.thrusts.resize(m + k);
  out.thrusts.head(m) = scaled_.thrusts.head(m);
  out.thrusts.tail(k) = angles_ + scaled_.thrusts.tail(k).cwiseProduct(per_unit_);
  out.saturated = scaled_.saturated;
}

void Actuation::respond(const In &state, const In &commands, const In &joint_torques, const In &fin_commands,
                        const FinFlow &flow, Response &out) const {
  check(state, state_size_, "state");
  check(commands, n_thrusters(), "commands");
  check(joint_torques, effort_limits_.size(), "joint_torques");
  check(fin_commands, n_fins(), "fin_commands");
  const long m = n_thrusters(), k = n_fins();
  if (k && flow.velocity.cols() != k) throw InputError("flow", "needs one velocity per fin");
  out.thrusts.resize(m);
  out.rate.resize(state_size_);
  for (long i = 0; i < m; ++i) {
    const ThrusterChain &thruster = thrusters_[i];
    const double s = offsets_[i] < 0 ? 0.0 : state[offsets_[i]];  // a ZeroOrder rotor reads no state
    out.thrusts[i] = thruster.thrust(s, commands[i]);
    if (offsets_[i] >= 0) out.rate[offsets_[i]] = thruster.state_rate(s, commands[i]);
  }
  // Actuation._fin_response: each fin's angle (a ZeroOrder fin's is its limited command) and its rate
  out.fin_angles.resize(k);
  out.fin_wrenches.resize(6, k);
  Vector6 fin_sum = Vector6::Zero();
  for (long i = 0; i < k; ++i) {
    const FinModel &fin = fins_[i];
    const int at = offsets_[m + i];
    const double s = at < 0 ? 0.0 : state[at], input = fin.dynamics_input(fin_commands[i]);
    out.fin_angles[i] = fin.dynamics.rotor_speed(s, input);
    if (at >= 0) out.rate[at] = fin.dynamics.rate(s, input);
    out.fin_wrenches.col(i) = fin.wrench(out.fin_angles[i], flow.velocity.col(i));
    fin_sum += out.fin_wrenches.col(i);
  }
  // Actuation.generalized_force: B f, then the fins' summed wrench added
  out.tau.resize(nv());
  out.tau.head<6>().noalias() = matrix_ * out.thrusts;
  if (k) out.tau.head<6>() += fin_sum;
  out.tau.tail(effort_limits_.size()) = joint_torques;
}

bool Actuation::saturates(const In &commands) const {
  check(commands, n_thrusters(), "commands");
  for (long i = 0; i < n_thrusters(); ++i) {
    const double thrust = thrusters_[i].steady_thrust(commands[i]);
    if (thrust <= thrusters_[i].range_min || thrust >= thrusters_[i].range_max) return true;
  }
  return false;
}

void Actuation::steady_state(const In &commands, VectorX &out) const {
  check(commands, n_thrusters(), "commands");
  out.resize(state_size_);
  for (long i = 0; i < n_thrusters(); ++i)
    if (offsets_[i] >= 0) out[offsets_[i]] = thrusters_[i].steady_state(commands[i]);
  for (long i = 0; i < n_fins(); ++i)  // the fins at rest at command 0 (Actuation.steady_state's default)
    if (offsets_[n_thrusters() + i] >= 0)
      out[offsets_[n_thrusters() + i]] = fins_[i].dynamics.steady_state(fins_[i].dynamics_input(0.0));
}

}  // namespace uvms_native
