// One concern: a thruster's chain from command to thrust (actuation.hpp), as uvms_pin/actuation/thruster.py,
// rotor.py and conversion.py compute it element by element (numpy's operations, in their order).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "actuation.hpp"

namespace uvms_native {

namespace {

// numpy.sign: 1, -1, +0 for either zero, NaN for NaN
double sign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : (x == 0 ? 0.0 : x)); }

double signed_root(double b) { return sign(b) * std::sqrt(std::abs(b)); }  // conversion._signed_root

double clip(double x, double low, double high) { return std::min(std::max(x, low), high); }  // numpy.clip

// thruster._scaled: efficiency * value, 0 for a zero efficiency even where value is infinite
double scaled(double efficiency, double value) { return efficiency == 0 ? 0.0 : efficiency * value; }

// numpy.interp(x, xs, ys) with numpy's own steps (numpy/_core/src/multiarray/compiled_base.c, arr_interp):
// the end values outside and at the last knot, the table's value at a knot, else slope (x - x_j) + y_j
// (from the segment's right end should that not be finite).
double interp(double x, const std::vector<double> &xs, const std::vector<double> &ys) {
  const long n = static_cast<long>(xs.size());
  const long j = static_cast<long>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin()) - 1;
  if (j < 0) return ys.front();
  if (j >= n - 1 || xs[j] == x) return ys[j];
  const double slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j]);
  double out = slope * (x - xs[j]) + ys[j];
  if (std::isnan(out)) {
    out = slope * (x - xs[j + 1]) + ys[j + 1];
    if (std::isnan(out) && ys[j] == ys[j + 1]) out = ys[j];
  }
  return out;
}

// conversion._crossing: where segment (i, j) of the table (xs, ys) crosses `target`
double crossing(const std::vector<double> &xs, const std::vector<double> &ys, long i, long j, double target) {
  const double rise = ys[j] > ys[i] ? ys[j] - ys[i] : 1.0;
  return xs[i] + (target - ys[i]) / rise * (xs[j] - xs[i]);
}

}  // namespace

// -- rotor.py ----------------------------------------------------------------------------------------
double RotorModel::rate(double s, double u) const {
  const std::vector<double> &p = parameters;
  switch (kind) {
    case ZeroOrder:
      return 0.0;
    case FirstOrder:
      return (u - s) / p[0];
    case Yoerger:
      return p[1] * u - p[0] * s * std::abs(s);
    case Bessa:
      return (p[3] / p[4] * u - p[1] * s - p[2] * s * std::abs(s)) / p[0];
  }
  return 0.0;
}

double RotorModel::steady_state(double u) const {
  if (!std::isfinite(u)) return u;
  const std::vector<double> &p = parameters;
  switch (kind) {
    case ZeroOrder:
    case FirstOrder:
      return u;
    case Yoerger:
      return sign(u) * std::sqrt(p[1] * std::abs(u) / p[0]);
    case Bessa: {
      // Kv2 s|s| + Kv1 s = c, in the form without cancellation (rotor.py)
      const double c = p[3] / p[4] * u;
      const double denominator = p[1] + std::sqrt(p[1] * p[1] + 4.0 * p[2] * std::abs(c));
      return denominator > 0 ? 2.0 * c / denominator : 0.0;
    }
  }
  return u;
}

double RotorModel::steady_input(double w) const {
  const std::vector<double> &p = parameters;
  switch (kind) {
    case ZeroOrder:
    case FirstOrder:
      return w;
    case Yoerger:
      return p[0] * w * std::abs(w) / p[1];
    case Bessa:
      return p[4] / p[3] * (p[1] * w + p[2] * w * std::abs(w));
  }
  return w;
}

// -- conversion.py -----------------------------------------------------------------------------------
ThrustCurve::ThrustCurve(Kind kind, std::vector<double> parameters, std::vector<double> inputs,
                         std::vector<double> outputs, double sign)
    : kind(kind), parameters_(std::move(parameters)), inputs_(std::move(inputs)), outputs_(std::move(outputs)),
      sign_(sign) {
  for (double output : outputs_) mirrored_.push_back(sign_ * output);
}

double ThrustCurve::thrust(double w) const {
  const std::vector<double> &p = parameters_;
  switch (kind) {
    case Basic:
      return p[0] * w * std::abs(w);
    case DeadZone: {
      const double b = w * std::abs(w);
      const double below = p[0] * (std::min(b, p[2]) - p[2]);
      const double above = p[1] * (std::max(b, p[3]) - p[3]);
      return below + above;
    }
    case LinearInterp:
      return interp(w, inputs_, outputs_);
  }
  return 0.0;
}

double ThrustCurve::rotor_speed_for(double thrust) const {
  const std::vector<double> &p = parameters_;
  switch (kind) {
    case Basic:
      return signed_root(thrust / p[0]);
    case DeadZone:
      return signed_root(thrust > 0 ? thrust / p[1] + p[3] : (thrust < 0 ? thrust / p[0] + p[2] : 0.0));
    case LinearInterp: {
      // the preimage [low, high] of the thrust, and its point closest to 0 (conversion.py)
      const std::vector<double> &y = mirrored_, &x = inputs_;
      const long n = static_cast<long>(y.size());
      const double target = clip(sign_ * thrust, y.front(), y.back());
      const long first = static_cast<long>(std::lower_bound(y.begin(), y.end(), target) - y.begin());
      const long last = static_cast<long>(std::upper_bound(y.begin(), y.end(), target) - y.begin()) - 1;
      const double low = y[first] == target ? x[first] : crossing(x, y, std::max(first - 1, 0L), first, target);
      const double high = y[last] == target ? x[last] : crossing(x, y, last, std::min(last + 1, n - 1), target);
      return clip(0.0, low, high);
    }
  }
  return 0.0;
}

// -- thruster.py -------------------------------------------------------------------------------------
double ThrusterChain::input(double command) const { return gain * clip(command, clamp_min, clamp_max); }

double ThrusterChain::thrust_of_speed(double w) const {
  return clip(scaled(thrust_efficiency, curve.thrust(w)), thrust_min, thrust_max);
}

double ThrusterChain::thrust(double state, double command) const {
  return thrust_of_speed(scaled(propeller_efficiency, rotor.rotor_speed(state, input(command))));
}

double ThrusterChain::state_rate(double state, double command) const { return rotor.rate(state, input(command)); }

double ThrusterChain::steady_state(double command) const { return rotor.steady_state(input(command)); }

double ThrusterChain::steady_thrust(double command) const {
  return thrust_of_speed(scaled(propeller_efficiency, rotor.steady_state(input(command))));
}

double ThrusterChain::command_for(double thrust) const {
  const double held = clip(thrust, range_min, range_max);
  if (range_min == range_max) return clip(0.0, clamp_min, clamp_max);
  const double speed = curve.rotor_speed_for(held / thrust_efficiency) / propeller_efficiency;
  return clip(rotor.steady_input(speed) / gain, clamp_min, clamp_max);
}

}  // namespace uvms_native
