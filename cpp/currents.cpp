// One concern: the built-in currents (currents.hpp), each as its Python twin in uvms_pin/currents.py computes.
#include "currents.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace uvms_native {

namespace {

using Gradient = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;

// The index j with xs[j] <= x < xs[j + 1] (numpy.searchsorted(xs, x, side="right") - 1): -1 below xs[0].
long segment(const std::vector<double> &xs, double x) {
  return static_cast<long>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin()) - 1;
}

// numpy.interp(x, xs, column i of ys), component by component, with numpy's own steps (numpy/core/src/
// multiarray/compiled_base.c, arr_interp): the end values outside, the table's value at a breakpoint, else
// slope (x - x_j) + y_j (and from the right end of the segment should that not be finite).
Vector3 interpolated(const std::vector<double> &xs, const std::vector<Vector3> &ys, double x) {
  const long n = static_cast<long>(xs.size()), j = segment(xs, x);
  if (j < 0) return ys.front();
  if (j >= n - 1) return ys.back();
  if (xs[j] == x) return ys[j];
  Vector3 out;
  for (int i = 0; i < 3; ++i) {
    const double slope = (ys[j + 1][i] - ys[j][i]) / (xs[j + 1] - xs[j]);
    out[i] = slope * (x - xs[j]) + ys[j][i];
    if (std::isnan(out[i])) {
      out[i] = slope * (x - xs[j + 1]) + ys[j + 1][i];
      if (std::isnan(out[i]) && ys[j][i] == ys[j + 1][i]) out[i] = ys[j][i];
    }
  }
  return out;
}

// (y_{k+1} - y_k) / (x_{k+1} - x_k) on the segment of x, for x_0 <= x < x_last (zero elsewhere).
Vector3 slope(const std::vector<double> &xs, const std::vector<Vector3> &ys, double x) {
  if (xs.size() < 2 || !(xs.front() <= x && x < xs.back())) return Vector3::Zero();
  const long k = std::clamp(segment(xs, x), 0L, static_cast<long>(xs.size()) - 2);
  return (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k]);
}

void check_table(const std::vector<double> &xs, std::size_t rows, const char *field) {
  if (xs.empty() || rows != xs.size()) throw InputError(field, "needs one row of velocities per entry");
  for (std::size_t i = 1; i < xs.size(); ++i)
    if (!(xs[i] > xs[i - 1])) throw InputError(field, "must be strictly increasing");
}

void add_to_all(const Vector3 &velocity, const Vector3 &time_rate, FlowRows &rows) {
  for (Eigen::Index b = 0; b < rows.velocity.rows(); ++b) {
    rows.velocity.row(b) += velocity.transpose();
    rows.time_rate.row(b) += time_rate.transpose();
  }
}

}  // namespace

void Current::rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const {
  rows.resize(static_cast<Eigen::Index>(centres.size()));
  add_rows(t, centres, rows);
}

UniformCurrent::UniformCurrent(std::vector<double> times, std::vector<Vector3> velocities)
    : times_(std::move(times)), velocities_(std::move(velocities)) {
  if (times_.empty()) {
    if (velocities_.size() != 1) throw InputError("velocity", "a steady current has one velocity");
  } else {
    check_table(times_, velocities_.size(), "times");
  }
}

void UniformCurrent::add_rows(double t, const std::vector<Vector3> &, FlowRows &rows) const {
  if (times_.empty()) {
    add_to_all(velocities_.front(), Vector3::Zero(), rows);
    return;
  }
  add_to_all(interpolated(times_, velocities_, t), slope(times_, velocities_, t), rows);
}

ProfileCurrent::ProfileCurrent(std::vector<double> depths, std::vector<Vector3> velocities)
    : depths_(std::move(depths)), velocities_(std::move(velocities)) {
  check_table(depths_, velocities_.size(), "depths");
}

void ProfileCurrent::add_rows(double, const std::vector<Vector3> &centres, FlowRows &rows) const {
  for (std::size_t b = 0; b < centres.size(); ++b) {
    const double z = centres[b][2];
    const Eigen::Index row = static_cast<Eigen::Index>(b);
    rows.velocity.row(row) += interpolated(depths_, velocities_, z).transpose();
    Gradient(rows.gradient.row(row).data()).col(2) += slope(depths_, velocities_, z);
  }
}

GaussMarkovCurrent::GaussMarkovCurrent(std::vector<double> times, Cubics cubics, Vector3 last)
    : times_(std::move(times)), cubics_(std::move(cubics)), last_(std::move(last)) {
  if (times_.size() < 2 || cubics_.size() != times_.size() - 1)
    throw InputError("cubics", "needs one cubic per interval between at least two times");
  check_table(times_, times_.size(), "times");
}

void GaussMarkovCurrent::add_rows(double t, const std::vector<Vector3> &, FlowRows &rows) const {
  // the speed and angles x = [V, h, v] and their rates, held at the ends of the drawn span (GaussMarkov._at)
  Vector3 x, rate = Vector3::Zero();
  if (t <= 0.0) {
    x = cubics_.front().row(3).transpose();  // the first cubic's constant term: the first draw (scipy's c[3] = y)
  } else if (t >= times_.back()) {
    x = last_;
  } else {
    // scipy's PPoly evaluation (scipy/interpolate/_ppoly.pyx, evaluate_poly1): the sum of c_k s^(3-k), and
    // of the derivative's terms (3 - k) c_k s^(2-k), lowest power first, the powers made by products
    const long i = std::clamp(segment(times_, t), 0L, static_cast<long>(cubics_.size()) - 1);
    const auto &c = cubics_[static_cast<std::size_t>(i)];
    const double s = t - times_[static_cast<std::size_t>(i)], s2 = s * s, s3 = s2 * s;
    for (int p = 0; p < 3; ++p) {
      x[p] = 0.0 + c(3, p) * 1.0 + c(2, p) * s + c(1, p) * s2 + c(0, p) * s3;
      rate[p] = 0.0 + c(2, p) * 1.0 * 1.0 + c(1, p) * s * 2.0 + c(0, p) * s2 * 3.0;
    }
  }
  const double V = x[0], sh = std::sin(x[1]), ch = std::cos(x[1]), sv = std::sin(x[2]), cv = std::cos(x[2]);
  const double dV = rate[0], dh = rate[1], dv = rate[2];
  const Vector3 velocity(V * sh * cv, V * ch * cv, -V * sv);
  const Vector3 time_rate(dV * sh * cv + V * ch * cv * dh - V * sh * sv * dv,
                          dV * ch * cv - V * sh * cv * dh - V * ch * sv * dv, -dV * sv - V * cv * dv);
  add_to_all(velocity, time_rate, rows);
}

SumCurrent::SumCurrent(std::vector<std::shared_ptr<const Current>> parts) : parts_(std::move(parts)), uniform_(true) {
  if (parts_.empty()) throw InputError("parts", "needs at least one current");
  for (const auto &part : parts_) {
    if (!part) throw InputError("parts", "has no current");
    uniform_ = uniform_ && part->uniform();
  }
}

void SumCurrent::add_rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const {
  for (const auto &part : parts_) part->add_rows(t, centres, rows);
}

}  // namespace uvms_native
