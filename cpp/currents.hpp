// The built-in currents of uvms_pin/currents.py, evaluated in C++: each gives every body's rows (velocity,
// time rate, gradient; earth frame, NED) at the body centres the plant computes, so that an evaluation in a
// current needs no Python. Each follows its Python twin's operations in the same order (the formulas and
// their sources are in uvms_pin/currents.py's docstrings); uvms_pin/native.py builds them from the Python
// currents. Other native code (a closed loop) holds a `const Current &` and calls Plant's in-current overloads.
#pragma once

#include <memory>
#include <vector>

#include "plant.hpp"

namespace uvms_native {

class Current {
 public:
  virtual ~Current() = default;
  // True when the velocity does not depend on the position (the centres are then not read).
  virtual bool uniform() const = 0;
  // Add this current's velocity, time rate and gradient at time t (s) and at each centre (earth, m) to `rows`
  // (one row per centre, sized by the caller).
  virtual void add_rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const = 0;
  // `rows` = this current at time t and the centres: resized to one row per centre, zeroed, then added.
  void rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const;
};

// uvms_pin.currents.Uniform: one velocity (no times), or velocities tabulated at increasing times, linearly
// interpolated as numpy.interp does and held at the ends; the time rate is the segment's slope.
class UniformCurrent : public Current {
 public:
  UniformCurrent(std::vector<double> times, std::vector<Vector3> velocities);
  bool uniform() const override { return true; }
  void add_rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const override;

 private:
  std::vector<double> times_;  // empty for a steady current
  std::vector<Vector3> velocities_;
};

// uvms_pin.currents.Profile: velocities at increasing depths, interpolated in depth (numpy.interp) and held
// at the ends; the gradient is the table's slope in depth, G[:, 2].
class ProfileCurrent : public Current {
 public:
  ProfileCurrent(std::vector<double> depths, std::vector<Vector3> velocities);
  bool uniform() const override { return false; }
  void add_rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const override;

 private:
  std::vector<double> depths_;
  std::vector<Vector3> velocities_;
};

// uvms_pin.currents.GaussMarkov: the speed V and the angles h, v of its seeded draws, joined by scipy's
// PchipInterpolator. This takes that interpolant as scipy holds it (a PPoly: breakpoints, and per interval
// and process the four coefficients of the cubic in t - t_i, highest first) and the last draw, and evaluates
// the cubics as scipy does; the draws themselves stay the Python side's (numpy's seeded generator, made once
// per current).
class GaussMarkovCurrent : public Current {
 public:
  using Cubics = std::vector<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>>;
  GaussMarkovCurrent(std::vector<double> times, Cubics cubics, Vector3 last);
  bool uniform() const override { return true; }
  void add_rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const override;

 private:
  std::vector<double> times_;
  Cubics cubics_;  // one per interval [times_[i], times_[i + 1])
  Vector3 last_;   // the last draw, held after the drawn span
};

// uvms_pin.currents.Sum: the parts' rows added.
class SumCurrent : public Current {
 public:
  explicit SumCurrent(std::vector<std::shared_ptr<const Current>> parts);
  bool uniform() const override { return uniform_; }
  void add_rows(double t, const std::vector<Vector3> &centres, FlowRows &rows) const override;

 private:
  std::vector<std::shared_ptr<const Current>> parts_;
  bool uniform_;
};

}  // namespace uvms_native
