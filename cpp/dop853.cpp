// One concern: the DOP853 integrator (dop853.hpp; Hairer, Norsett and Wanner, secs. II.4 and II.10).
#include "dop853.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace uvms_native {

namespace {

constexpr int STAGES = 12;
constexpr double SAFETY = 0.9, MIN_FACTOR = 0.2, MAX_FACTOR = 10.0;
// the step grows as error^(-1/(q+1)) with q = 7, the order of the error estimator
constexpr double ERROR_EXPONENT = -1.0 / 8.0;

double rms(const VectorX &x) { return x.norm() / std::sqrt(static_cast<double>(x.size())); }

}  // namespace

Dop853::Dop853(System &system, Tableau tableau, double rtol, double atol)
    : system_(system), tab_(std::move(tableau)), rtol_(rtol), atol_(atol) {
  if (tab_.A.rows() != 16 || tab_.A.cols() != 16 || tab_.C.size() != 16 || tab_.B.size() != STAGES ||
      tab_.E3.size() != STAGES + 1 || tab_.E5.size() != STAGES + 1 || tab_.D.rows() != 4 || tab_.D.cols() != 16)
    throw InputError("tableau", "does not have the shapes of Hairer's DOP853 coefficients");
  if (!(rtol > 0.0) || !(atol > 0.0)) throw InputError("tolerance", "must be > 0");
  const Eigen::Index n = system.size();
  K_ = RowMatrixX::Zero(16, n);
  F_ = RowMatrixX::Zero(7, n);
  y.resize(n);
  y_old.resize(n);
  f.resize(n);
  y_new_.resize(n);
  scale_.resize(n);
  work_.resize(n);
}

void Dop853::start(double t0, const Eigen::Ref<const VectorX> &y0, double bound) {
  t = t_old = t0;
  t_bound = bound;
  y = y0;
  system_.rhs(t, y.data(), f.data());
  dense_ready_ = false;
  // the first step (Hairer et al., sec. II.4): from the sizes of y0, f0 and of the rate's change over a trial step
  const double interval = std::abs(t_bound - t0);
  if (interval == 0.0) {
    h_abs_ = 0.0;
    return;
  }
  scale_ = atol_ + y.array().abs() * rtol_;
  const double d0 = rms((y.array() / scale_.array()).matrix()), d1 = rms((f.array() / scale_.array()).matrix());
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, interval);
  y_new_ = y + h0 * f;
  system_.rhs(t0 + h0, y_new_.data(), work_.data());
  const double d2 = rms(((work_ - f).array() / scale_.array()).matrix()) / h0;
  const double h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? std::max(1e-6, h0 * 1e-3)
                                                 : std::pow(0.01 / std::max(d1, d2), 1.0 / 8.0);
  h_abs_ = std::min({100.0 * h0, h1, interval});
}

void Dop853::stages(double h) {
  K_.row(0) = f.transpose();
  for (int s = 1; s < STAGES; ++s) {
    work_.setZero();
    for (int j = 0; j < s; ++j) work_ += tab_.A(s, j) * K_.row(j).transpose();
    work_ = y + h * work_;
    system_.rhs(t + tab_.C[s] * h, work_.data(), K_.row(s).data());
  }
  work_.setZero();
  for (int j = 0; j < STAGES; ++j) work_ += tab_.B[j] * K_.row(j).transpose();
  y_new_ = y + h * work_;
  system_.rhs(t + h, y_new_.data(), K_.row(STAGES).data());
}

double Dop853::error_norm(double h) const {
  double err5 = 0.0, err3 = 0.0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    double e5 = 0.0, e3 = 0.0;
    for (int j = 0; j <= STAGES; ++j) {
      e5 += K_(j, i) * tab_.E5[j];
      e3 += K_(j, i) * tab_.E3[j];
    }
    e5 /= scale_[i];
    e3 /= scale_[i];
    err5 += e5 * e5;
    err3 += e3 * e3;
  }
  if (err5 == 0.0 && err3 == 0.0) return 0.0;
  return std::abs(h) * err5 / std::sqrt((err5 + 0.01 * err3) * static_cast<double>(y.size()));
}

Dop853::Status Dop853::step() {
  if (t >= t_bound) return Status::finished;
  const double min_step = 10.0 * std::abs(std::nextafter(t, std::numeric_limits<double>::infinity()) - t);
  double h_abs = std::max(h_abs_, min_step), h = 0.0, t_new = t;
  bool rejected = false;
  while (true) {
    if (h_abs < min_step) return Status::too_small;
    t_new = std::min(t + h_abs, t_bound);
    h = t_new - t;
    h_abs = std::abs(h);
    stages(h);
    scale_ = atol_ + y.array().abs().max(y_new_.array().abs()) * rtol_;
    const double error = error_norm(h);
    if (error < 1.0) {
      double factor = error == 0.0 ? MAX_FACTOR : std::min(MAX_FACTOR, SAFETY * std::pow(error, ERROR_EXPONENT));
      if (rejected) factor = std::min(1.0, factor);
      h_abs *= factor;
      break;
    }
    h_abs *= std::max(MIN_FACTOR, SAFETY * std::pow(error, ERROR_EXPONENT));
    rejected = true;
  }
  h_previous_ = h;
  t_old = t;
  t = t_new;
  std::swap(y_old, y);
  std::swap(y, y_new_);
  f = K_.row(STAGES).transpose();
  h_abs_ = h_abs;
  dense_ready_ = false;
  return t >= t_bound ? Status::finished : Status::stepped;
}

void Dop853::dense(double time, double *out) {
  const Eigen::Index n = y.size();
  const double h = h_previous_;
  if (!dense_ready_) {  // the three extra stages (rows 13-15 of A), then the interpolant's seven coefficients
    for (int s = STAGES + 1; s < 16; ++s) {
      work_.setZero();
      for (int j = 0; j < s; ++j) work_ += tab_.A(s, j) * K_.row(j).transpose();
      work_ = y_old + h * work_;
      system_.rhs(t_old + tab_.C[s] * h, work_.data(), K_.row(s).data());
    }
    const VectorX delta = y - y_old;
    F_.row(0) = delta.transpose();
    F_.row(1) = (h * K_.row(0).transpose() - delta).transpose();
    F_.row(2) = (2.0 * delta - h * (f + K_.row(0).transpose())).transpose();
    F_.bottomRows<4>().noalias() = h * (tab_.D * K_);
    dense_ready_ = true;
  }
  // Horner's scheme in x and 1 - x alternately, x = (time - t_old) / h
  const double x = (time - t_old) / (t - t_old);
  Eigen::Map<VectorX> result(out, n);
  result.setZero();
  for (int i = 0; i < 7; ++i) {
    result += F_.row(6 - i).transpose();
    result *= (i % 2 == 0) ? x : 1.0 - x;
  }
  result += y_old;
}

}  // namespace uvms_native
