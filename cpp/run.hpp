// A whole run of the native closed loop: DOP853 from event to event, re-basing on the manifold, sampling from
// the dense output and recording each sample, as uvms_pin/simulation/integrate.py does over solve_ivp
// (its Events: re-basing, rest, divergence, region entry, Ctrl-C), with no Python per step or per sample.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "dop853.hpp"
#include "loop.hpp"

namespace uvms_native {

// A region's entry condition (RegionController.entry_conditions): sign * max_j f_j over the objectives of its
// boundary (without the potential's margin), the indices j into its point's boundary stack (RunSpec);
// entered once below -entry_margin.
struct EntryRegion {
  int point = 0;      // 0: the vehicle (eta), 1: the end effector (p_e)
  double sign = 1.0;  // -1 for a repulsive region
  std::vector<Eigen::Index> objectives;
};

struct RunSpec {
  double t_final = 0.0, rtol = 0.0, atol = 0.0, rest_speed = 0.0, max_speed = 0.0;
  double rebase_angle = 1.0, entry_margin = 0.0;
  std::vector<double> samples;   // the sample times (s), increasing
  std::vector<EntryRegion> regions;
  QuadraticStack boundary[2];    // the regions' boundary objectives, the vehicle's and the end effector's
  // per region, then per condition of the loop's own (Loop::conditions): 0 if entered at the start, NaN
  // otherwise; completed by the run
  std::vector<double> entry;
  long check_every = 200;        // accepted steps between two calls of `check`
};

enum class RunStatus { finished = 0, interrupted = 1, diverged = 2, gave_up = 3, not_finite = 4 };

struct RunResult {
  RunStatus status = RunStatus::finished;
  double t_end = 0.0;              // where the run stopped: t_final, Ctrl-C, divergence or failure (s)
  VectorX y_end;                   // the state there (for an error's report)
  double rest_time = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> entry;
  // the samples, row by row: t, q (nq), y without delta (nv + k + r), eta, p_e (6), tau (nv), V, monitors,
  // actuators (Loop::record)
  std::vector<double> t, q, states, eta, p_e, tau, V, monitors, actuators;
  long n_rhs = 0;
};

// Integrate `loop` from y0 at t = 0 (its q_ref moves at each re-basing). `check(t)` is called every
// spec.check_every accepted steps (the Python side checks for Ctrl-C there, and shows progress); true stops
// the run at the end of that step, as the Python path's Ctrl-C event does.
RunResult run(Loop &loop, const Tableau &tableau, RunSpec spec, const VectorX &y0,
              const std::function<bool(double)> &check);

}  // namespace uvms_native
