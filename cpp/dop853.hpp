// An adaptive explicit Runge-Kutta integrator: Dormand and Prince's 8(5,3) pair with its 7th-order dense
// output (Hairer, Norsett and Wanner, "Solving Ordinary Differential Equations I", 2nd ed., sec. II.10, and
// Hairer's DOP853 code), with the step-size control and the first-step choice of scipy.integrate's DOP853
// (Hairer et al., sec. II.4), so that a run takes the same steps as solve_ivp(method="DOP853").
//
// The tableau is passed in (the Python side reads Hairer's published coefficients from
// scipy.integrate._ivp.dop853_coefficients, uvms_pin/simulation/native_engine.py).
#pragma once

#include "plant.hpp"

namespace uvms_native {

// Hairer's coefficients: A (16, 16) and C (16,) of the 12 stages and the dense output's 3 extra ones (rows
// 13-15; row 12 is the step's last rate), B (12,), the error weights E3 and E5 (13,), the interpolant's D (4, 16).
struct Tableau {
  RowMatrixX A, D;
  VectorX B, C, E3, E5;
};

// A first-order system dy/dt = f(t, y).
class System {
 public:
  virtual ~System() = default;
  virtual Eigen::Index size() const = 0;
  virtual void rhs(double t, const double *y, double *dy) = 0;
};

class Dop853 {
 public:
  enum class Status { stepped, finished, too_small };

  Dop853(System &system, Tableau tableau, double rtol, double atol);

  // Start at (t0, y0) towards t_bound: the rate there and the first step (two right-hand sides).
  void start(double t0, const Eigen::Ref<const VectorX> &y0, double t_bound);
  // One accepted step (rejected trials repeat inside); `finished` once t reaches t_bound, `too_small` if the
  // step falls below 10 ulps of t.
  Status step();
  // y at t_old <= t <= t (the last step's interpolant; its three extra stages are computed on first use).
  void dense(double time, double *out);

  double h_abs() const { return h_abs_; }  // the next step's size, as the control proposes it
  double t = 0.0, t_old = 0.0, t_bound = 0.0;
  VectorX y, y_old, f;

 private:
  void stages(double h);            // K[1..12], y_new, f_new from (t, y, f)
  double error_norm(double h) const;  // Hairer's combined 5th/3rd-order estimate, scaled
  System &system_;
  Tableau tab_;
  double rtol_, atol_, h_abs_ = 0.0, h_previous_ = 0.0;
  RowMatrixX K_, F_;  // the stages' rates (16, n) and the interpolant's coefficients (7, n)
  VectorX y_new_, scale_, work_;
  bool dense_ready_ = false;
};

}  // namespace uvms_native
