// The actuation of uvms_pin/actuation/ in C++, for thrusters: each thruster's chain from command to thrust
// (thruster.py, rotor.py, conversion.py), the three allocators (allocation.py; the bounded one on ProxQP's
// C++ API) and the path of pipeline.py's Actuation: command(tau), then respond(rotor states, commands,
// joint torques). Each follows its Python twin's operations in the same order (the formulas and their
// sources are in those modules' docstrings); uvms_pin/native_actuation.py builds them from the Python objects.
// A closed loop holds an Actuation and calls command and respond with its own Command and Response.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "plant.hpp"

namespace uvms_native {

// A bounded least-squares stage that ProxQP left unsolved: the stage, ProxQP's status and its iterations
// (the Python boundary raises uvms_pin's AllocationError with them): "status|stage|iterations".
struct AllocationFailed : std::runtime_error {
  AllocationFailed(const std::string &stage, const std::string &status, long iterations)
      : std::runtime_error(status + "|" + stage + "|" + std::to_string(iterations)),
        stage(stage), status(status), iterations(iterations) {}
  std::string stage, status;
  long iterations;
};

// rotor.py: the <dynamics> types. `parameters` in the Python constructor's order.
struct RotorModel {
  enum Kind { ZeroOrder, FirstOrder, Yoerger, Bessa } kind;
  std::vector<double> parameters;  // (), (tau), (alpha, beta), (Jmsp, Kv1, Kv2, Kt, Rm)
  int state_size() const { return kind == ZeroOrder ? 0 : 1; }
  double rate(double state, double input) const;
  double rotor_speed(double state, double input) const { return kind == ZeroOrder ? input : state; }
  double steady_state(double input) const;  // +-inf for an infinite input
  double steady_input(double rotor_speed) const;
};

// conversion.py: the <conversion> types. `parameters`: (k) for Basic, (kL, kR, dL, dR) for the dead zone;
// LinearInterp's table in `inputs`, `outputs` (checked by the Python constructor).
struct ThrustCurve {
  enum Kind { Basic, DeadZone, LinearInterp } kind;
  // `sign`: LinearInterp's -1 for a decreasing table, mirrored (T -> -T) for the inverse
  ThrustCurve(Kind kind, std::vector<double> parameters, std::vector<double> inputs, std::vector<double> outputs,
              double sign);
  double thrust(double rotor_speed) const;
  double rotor_speed_for(double thrust) const;

 private:
  std::vector<double> parameters_, inputs_, outputs_, mirrored_;  // mirrored_ = sign * outputs_
  double sign_;
};

// thruster.py's Thruster: the chain, stage by stage, for one thruster.
struct ThrusterChain {
  RotorModel rotor;
  ThrustCurve curve;
  double clamp_min, clamp_max, gain, thrust_min, thrust_max, thrust_efficiency, propeller_efficiency;
  double range_min, range_max;  // Thruster.thrust_range: the steady thrusts the chain can reach (N)
  double input(double command) const;               // gain * clamp(command)
  double thrust_of_speed(double rotor_speed) const;  // the efficiency, the curve and the thrust limits
  double thrust(double state, double command) const;
  double state_rate(double state, double command) const;
  double steady_state(double command) const;
  double steady_thrust(double command) const;
  double command_for(double thrust) const;  // the held command whose steady thrust is `thrust`
};

struct Command;

// allocation.py's Allocator: its matrix B (6, m), the limits (N) and the bounds within round-off of them
// (Allocator._at_lower, _at_upper) and the thrusters that take part (lower < upper).
struct AllocatorLimits {
  Matrix6x matrix;
  VectorX lower, upper, at_lower, at_upper;
  std::vector<bool> active;
};

// Allocator.allocate: thrusts for a body wrench, clipped to the limits, and what they realise.
class Allocator {
 public:
  explicit Allocator(AllocatorLimits limits);
  virtual ~Allocator() = default;
  int size() const { return static_cast<int>(limits_.lower.size()); }
  // Fills out.thrusts, realised_wrench, unrealised_wrench and saturated.
  void allocate(const Vector6 &wrench, Command &out);

 protected:
  // The thrusts before the final clip (each allocator's _thrusts).
  virtual void free_thrusts(const Vector6 &wrench, VectorX &out) = 0;
  AllocatorLimits limits_;
};

// PseudoInverseClipping (scaled = false) and DirectionPreservingScaling (scaled = true) on the Python
// allocator's pseudo-inverse (m, 6), zero rows for the inactive thrusters.
class PseudoInverseAllocator : public Allocator {
 public:
  PseudoInverseAllocator(AllocatorLimits limits, RowMatrixX pseudo_inverse, bool scaled);

 protected:
  void free_thrusts(const Vector6 &wrench, VectorX &out) override;

 private:
  RowMatrixX pseudo_inverse_;
  bool scaled_;
};

// BoundedLeastSquares: the pseudo-inverse solution when it is within the limits, else the two ProxQP stages,
// set up as the Python allocator sets up its two dense QPs (same matrices, settings and order of calls).
struct BoundedLeastSquaresArrays {
  RowMatrixX minimum_norm;  // (m, 6) pinv(W B)
  Vector6 weights;          // W
  RowMatrixX weighted;      // (6, m) W B
  RowMatrixX hessian;       // (m, m) (W B)^T (W B): the nearest-wrench stage's H
  RowMatrixX range_basis;   // (rank, 6) the equality's rows on range(W B)
  RowMatrixX equality;      // (rank, m) range_basis (W B): the smallest-thrust stage's A
  double scale;             // the unit of the solved thrusts (N)
  bool unlimited;           // no finite limit: the pseudo-inverse is the answer
  double eps_abs, eps_rel;  // ProxQP's settings, as the Python problems have them
  long max_iter;
};

class BoundedLeastSquaresAllocator : public Allocator {
 public:
  BoundedLeastSquaresAllocator(AllocatorLimits limits, BoundedLeastSquaresArrays arrays);
  ~BoundedLeastSquaresAllocator() override;

 protected:
  void free_thrusts(const Vector6 &wrench, VectorX &out) override;

 private:
  struct Problems;  // the two ProxQP problems (allocation.cpp), kept out of this header
  // A stage's solution; null for a smallest-thrusts stage ProxQP reports infeasible (allocation.py's _solved).
  const VectorX *solved(bool nearest);
  BoundedLeastSquaresArrays a_;
  std::unique_ptr<Problems> problems_;
};

// ActuatorCommand of pipeline.py, with its Allocation's arrays.
struct Command {
  VectorX thrusts;            // (m,) allocated (N)
  VectorX commands;           // (m,) the held commands of those thrusts
  VectorX joint_torques;      // (n,) clipped to the effort limits
  VectorX tau;                // (nv,) [B f; joint torques]
  VectorX unrealised;         // (nv,) tau asked minus tau
  Vector6 realised_wrench;    // B f
  Vector6 unrealised_wrench;  // wrench asked minus B f
  std::vector<bool> saturated;  // (m,) a thrust at one of its limits
};

// Actuation.respond: what the rotors deliver.
struct Response {
  VectorX thrusts;  // (m,) (N)
  VectorX tau;      // (nv,) [B f; joint torques]: the generalized force on the plant
  VectorX rate;     // (state_size,) the rotor states' rates (rad/s^2)
};

class Actuation {
 public:
  // `matrix` is the robot's thruster matrix (the applied force; the allocator has its own B).
  Actuation(std::vector<ThrusterChain> thrusters, std::shared_ptr<Allocator> allocator, Matrix6x matrix,
            VectorX effort_limits);
  int state_size() const { return state_size_; }
  int n_thrusters() const { return static_cast<int>(thrusters_.size()); }
  int nv() const { return 6 + static_cast<int>(effort_limits_.size()); }
  // Raises InputError for a tau of the wrong size or not finite (before anything is solved).
  void command(const In &tau, Command &out);
  // thrusts, generalized force and rotor rates at rotor state `state` under held commands and joint torques.
  void respond(const In &state, const In &commands, const In &joint_torques, Response &out) const;
  void respond(const In &state, const Command &command, Response &out) const {
    respond(state, command.commands, command.joint_torques, out);
  }
  bool saturates(const In &commands) const;  // a held command's steady thrust at a limit of its range
  void steady_state(const In &commands, VectorX &out) const;

 private:
  void check(const In &values, long size, const char *field) const;
  std::vector<ThrusterChain> thrusters_;
  std::vector<int> offsets_;  // thruster i's rotor state index (-1: none)
  std::shared_ptr<Allocator> allocator_;
  Matrix6x matrix_;
  VectorX effort_limits_;
  int state_size_ = 0;
};

}  // namespace uvms_native
