// One concern: pipeline.py's Actuation (actuation.hpp), from a generalized force to the commands, and from
// the rotor states and commands to what the thrusters deliver.
#include <algorithm>
#include <cmath>
#include <utility>

#include "actuation.hpp"

namespace uvms_native {

Actuation::Actuation(std::vector<ThrusterChain> thrusters, std::shared_ptr<Allocator> allocator, Matrix6x matrix,
                     VectorX effort_limits)
    : thrusters_(std::move(thrusters)), allocator_(std::move(allocator)), matrix_(std::move(matrix)),
      effort_limits_(std::move(effort_limits)) {
  const long m = static_cast<long>(thrusters_.size());
  if (m == 0 || !allocator_ || allocator_->size() != m || matrix_.cols() != m)
    throw InputError("allocator", "must be an allocator for the actuation's thrusters");
  for (const ThrusterChain &thruster : thrusters_) {
    offsets_.push_back(thruster.rotor.state_size() ? state_size_ : -1);
    state_size_ += thruster.rotor.state_size();
  }
}

void Actuation::check(const In &values, long size, const char *field) const {
  if (values.size() != size) throw InputError(field, "has the wrong size");
  if (!values.allFinite()) throw InputError(field, "is not finite");
}

void Actuation::command(const In &tau, Command &out) {
  check(tau, nv(), "tau");
  allocator_->allocate(tau.head<6>(), out);
  const long m = n_thrusters();
  out.commands.resize(m);
  for (long i = 0; i < m; ++i) out.commands[i] = thrusters_[i].command_for(out.thrusts[i]);
  out.joint_torques = tau.tail(effort_limits_.size()).cwiseMax(-effort_limits_).cwiseMin(effort_limits_);
  out.tau.resize(nv());
  out.tau << out.realised_wrench, out.joint_torques;
  out.unrealised = tau - out.tau;
}

void Actuation::respond(const In &state, const In &commands, const In &joint_torques, Response &out) const {
  check(state, state_size_, "state");
  check(commands, n_thrusters(), "commands");
  check(joint_torques, effort_limits_.size(), "joint_torques");
  const long m = n_thrusters();
  out.thrusts.resize(m);
  out.rate.resize(state_size_);
  for (long i = 0; i < m; ++i) {
    const ThrusterChain &thruster = thrusters_[i];
    const double s = offsets_[i] < 0 ? 0.0 : state[offsets_[i]];  // a ZeroOrder rotor reads no state
    out.thrusts[i] = thruster.thrust(s, commands[i]);
    if (offsets_[i] >= 0) out.rate[offsets_[i]] = thruster.state_rate(s, commands[i]);
  }
  out.tau.resize(nv());
  out.tau.head<6>().noalias() = matrix_ * out.thrusts;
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
}

}  // namespace uvms_native
