// One concern: a whole native run (run.hpp), event to event as uvms_pin/simulation/integrate.py drives
// solve_ivp: the events are evaluated on accepted steps only, located on the step's dense output, and a
// terminal one (re-basing, divergence) ends the step there; the integration restarts after a re-basing
// with a fresh first step, as a new solve_ivp segment does.
#include "run.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "root.hpp"

namespace uvms_native {

namespace {

constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
enum Event { REBASE = 0, REST = 1, DIVERGED = 2, ENTRIES = 3 };

class Events {
 public:
  Events(Loop &loop, const RunSpec &spec, const std::vector<double> &entry)
      : loop_(loop), spec_(spec), entry_(entry), q_(loop.nq()), own_(loop.condition_count()) {
    for (const QuadraticStack &stack : spec.boundary) values_.emplace_back(stack.d.size());
  }

  std::size_t size() const { return ENTRIES + entry_.size(); }

  // integrate.py's Events: 1 - |delta_rot|, |zeta| - rest, limit - |zeta|, and each region's condition + margin
  // (a region already entered is no longer watched: only its first entry counts), then the loop's own
  // conditions + margin at (t, y)
  void values(double t, const double *y, std::vector<double> &g) {
    const Eigen::Index nv = loop_.nv();
    const double speed = Eigen::Map<const VectorX>(y + nv, nv).norm();
    g.resize(size());
    g[REBASE] = spec_.rebase_angle - Eigen::Map<const Vector3>(y + 3).norm();
    g[REST] = speed - spec_.rest_speed;
    g[DIVERGED] = spec_.max_speed - speed;
    bool posed = false;
    for (std::size_t i = 0; i < spec_.regions.size(); ++i) {
      if (!std::isnan(entry_[i])) {
        g[ENTRIES + i] = 1.0;
        continue;
      }
      if (!posed) {
        loop_.configuration(y, q_);
        loop_.poses(q_, eta_, p_e_);
        Vector6 unused = Vector6::Zero();
        quadratic_potentials(eta_, spec_.boundary[0], unused, values_[0].data());
        quadratic_potentials(p_e_, spec_.boundary[1], unused, values_[1].data());
        posed = true;
      }
      const EntryRegion &region = spec_.regions[i];
      double worst = -std::numeric_limits<double>::infinity();
      for (Eigen::Index j : region.objectives) worst = std::max(worst, values_[region.point][j]);
      g[ENTRIES + i] = region.sign * worst + spec_.entry_margin;
    }
    const auto regions = static_cast<Eigen::Index>(spec_.regions.size());
    const auto watched = [&](Eigen::Index i) { return std::isnan(entry_[regions + i]); };
    bool any = false;
    for (Eigen::Index i = 0; i < own_.size(); ++i) any = any || watched(i);
    if (any) loop_.conditions(t, y, own_.data());
    for (Eigen::Index i = 0; i < own_.size(); ++i)
      g[ENTRIES + regions + i] = watched(i) ? own_[i] + spec_.entry_margin : 1.0;
  }

  // scipy's find_active_events: a crossing in the event's direction (0: either, -1: downwards)
  static bool crossed(std::size_t e, double before, double after) {
    const bool up = before <= 0.0 && after >= 0.0, down = before >= 0.0 && after <= 0.0;
    return e == REBASE ? (up || down) : down;
  }

 private:
  Loop &loop_;
  const RunSpec &spec_;
  const std::vector<double> &entry_;
  VectorX q_, own_;
  Vector6 eta_, p_e_;
  std::vector<std::vector<double>> values_;
};

// The root of event e on [a, b] along the dense output (root.hpp: as solve_ivp locates it).
double locate(Dop853 &solver, Events &events, std::size_t e, double a, double b, double ga, double gb,
              VectorX &y, std::vector<double> &g) {
  const auto value = [&](double t) {
    solver.dense(t, y.data());
    events.values(t, y.data(), g);
    return g[e];
  };
  return bracketed_root(value, a, b, ga, gb);
}

class Recording {
 public:
  Recording(Loop &loop, RunResult &out, std::size_t samples) : loop_(loop), out_(out), q_(loop.nq()) {
    const auto n = static_cast<std::size_t>(loop.size() - loop.nv()), nv = static_cast<std::size_t>(loop.nv());
    out.t.reserve(samples);
    out.q.reserve(samples * static_cast<std::size_t>(q_.size()));
    out.states.reserve(samples * n);
    out.tau.reserve(samples * nv);
    out.monitors.reserve(samples * static_cast<std::size_t>(loop.monitor_count()));
    out.actuators.reserve(samples * static_cast<std::size_t>(loop.actuator_count()));
  }

  // Keep the sample (t, y); false if y is not finite (the run then ends as the Python path's does).
  bool add(double t, const VectorX &y) {
    if (!y.allFinite()) return false;
    const Eigen::Index nv = loop_.nv();
    loop_.configuration(y.data(), q_);
    out_.t.push_back(t);
    out_.q.insert(out_.q.end(), q_.data(), q_.data() + q_.size());
    out_.states.insert(out_.states.end(), y.data() + nv, y.data() + y.size());
    const std::size_t at = out_.t.size() - 1;
    out_.eta.resize(6 * (at + 1));
    out_.p_e.resize(6 * (at + 1));
    out_.tau.resize(static_cast<std::size_t>(nv) * (at + 1));
    out_.V.resize(at + 1);
    const auto m = static_cast<std::size_t>(loop_.monitor_count());
    const auto a = static_cast<std::size_t>(loop_.actuator_count());
    out_.monitors.resize(m * (at + 1));
    out_.actuators.resize(a * (at + 1));
    loop_.record(t, q_, y.data() + nv, &out_.eta[6 * at], &out_.p_e[6 * at],
                 &out_.tau[static_cast<std::size_t>(nv) * at], out_.V[at], out_.monitors.data() + m * at,
                 out_.actuators.data() + a * at);
    return true;
  }

  double last() const { return out_.t.empty() ? -std::numeric_limits<double>::infinity() : out_.t.back(); }

 private:
  Loop &loop_;
  RunResult &out_;
  VectorX q_;
};

}  // namespace

RunResult run(Loop &loop, const Tableau &tableau, RunSpec spec, const VectorX &y0,
              const std::function<bool(double)> &check) {
  if (y0.size() != loop.size()) throw InputError("y0", "does not have the loop's state size");
  if (spec.entry.size() != spec.regions.size() + static_cast<std::size_t>(loop.condition_count()))
    throw InputError("entry", "needs one entry time per region and per condition of the loop's");
  for (const EntryRegion &region : spec.regions)
    for (Eigen::Index j : region.objectives)
      if (region.point < 0 || region.point > 1 || j < 0 ||
          j >= static_cast<Eigen::Index>(spec.boundary[region.point].d.size()))
        throw InputError("regions", "names an objective outside its point's boundary stack");
  RunResult out;
  out.entry = spec.entry;
  Events events(loop, spec, out.entry);
  Recording recording(loop, out, spec.samples.size());
  Dop853 solver(loop, tableau, spec.rtol, spec.atol);
  loop.n_rhs = 0;
  VectorX y = y0, at(y0.size());
  std::vector<double> g, g_new, scratch;
  std::size_t next = 0;  // the first sample not yet recorded
  long steps = 0;
  const auto stop = [&](RunStatus status, double t, const VectorX &state) -> RunResult {
    out.status = status;
    out.t_end = t;
    out.y_end = state;
    out.n_rhs = loop.n_rhs;
    return std::move(out);
  };
  solver.start(0.0, y, spec.t_final);
  events.values(0.0, y.data(), g);
  while (true) {
    const Dop853::Status status = solver.step();
    if (status == Dop853::Status::too_small) return stop(RunStatus::gave_up, solver.t, solver.y);
    ++steps;
    events.values(solver.t, solver.y.data(), g_new);
    const bool interrupted = spec.check_every > 0 && steps % spec.check_every == 0 && check(solver.t);
    // the step's events in time order, up to the first terminal one
    std::vector<std::pair<double, std::size_t>> found;
    for (std::size_t e = 0; e < g.size(); ++e)
      if (Events::crossed(e, g[e], g_new[e]))
        found.emplace_back(locate(solver, events, e, solver.t_old, solver.t, g[e], g_new[e], at, scratch), e);
    std::sort(found.begin(), found.end());
    double t_end = solver.t;
    std::size_t terminal = found.size();
    for (std::size_t i = 0; i < found.size() && terminal == found.size(); ++i)
      if (found[i].second == REBASE || found[i].second == DIVERGED) {
        terminal = i;
        t_end = found[i].first;
      }
    // the samples up to there, from the step's interpolant
    for (; next < spec.samples.size() && spec.samples[next] <= t_end; ++next) {
      solver.dense(spec.samples[next], at.data());
      if (!recording.add(spec.samples[next], at)) return stop(RunStatus::not_finite, spec.samples[next], at);
    }
    for (std::size_t i = 0; i < found.size() && i <= terminal; ++i) {
      const auto [time, e] = found[i];
      if (e == REST && std::isnan(out.rest_time)) out.rest_time = time;
      if (e >= ENTRIES && std::isnan(out.entry[e - ENTRIES])) out.entry[e - ENTRIES] = time;
    }
    if (terminal < found.size()) {
      solver.dense(t_end, at.data());
      if (found[terminal].second == DIVERGED) return stop(RunStatus::diverged, t_end, at);
      // re-base on the manifold and start a new segment there
      loop.rebase(at.data());
      solver.start(t_end, at, spec.t_final);
      events.values(t_end, at.data(), g);
      continue;
    }
    if (interrupted) {  // Ctrl-C: the samples so far, and the state it stopped at
      if (recording.last() < solver.t && !recording.add(solver.t, solver.y))
        return stop(RunStatus::not_finite, solver.t, solver.y);
      return stop(RunStatus::interrupted, solver.t, solver.y);
    }
    if (status == Dop853::Status::finished) return stop(RunStatus::finished, solver.t, solver.y);
    std::swap(g, g_new);
  }
}

}  // namespace uvms_native
