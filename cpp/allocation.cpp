// One concern: the thrust allocators (actuation.hpp), as uvms_pin/actuation/allocation.py computes them; the
// bounded least squares on ProxQP's dense C++ API (header-only, from the proxsuite wheel's cmeel prefix),
// without its vectorised (simde) build: the Python path loads ProxSuite's baseline build too (allocation.py).
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include <Eigen/SVD>
#include <proxsuite/proxqp/dense/dense.hpp>

#include "actuation.hpp"

namespace uvms_native {

namespace qp = proxsuite::proxqp;

// allocation.py's _RANK_TOLERANCE, relative to the largest free thrust: below it, a thrust is round-off
constexpr double FREE_THRUST_ROUND_OFF = 1e-12;

namespace {

const char *status_name(qp::QPSolverOutput status) {  // the Python enum's names
  switch (status) {
    case qp::QPSolverOutput::PROXQP_SOLVED:
      return "PROXQP_SOLVED";
    case qp::QPSolverOutput::PROXQP_MAX_ITER_REACHED:
      return "PROXQP_MAX_ITER_REACHED";
    case qp::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE:
      return "PROXQP_PRIMAL_INFEASIBLE";
    case qp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE:
      return "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE";
    case qp::QPSolverOutput::PROXQP_DUAL_INFEASIBLE:
      return "PROXQP_DUAL_INFEASIBLE";
    case qp::QPSolverOutput::PROXQP_NOT_RUN:
      return "PROXQP_NOT_RUN";
  }
  return "unknown";
}

// numpy.linalg.pinv(matrix, rcond): V diag(1/s) U^T over the singular values above rcond times the largest
RowMatrixX pseudo_inverse(const Eigen::MatrixXd &matrix, double rcond) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(matrix, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VectorX &s = svd.singularValues();
  VectorX inverse = VectorX::Zero(s.size());
  for (long i = 0; i < s.size(); ++i)
    if (s[i] > rcond * s[0]) inverse[i] = 1.0 / s[i];
  return svd.matrixV() * inverse.asDiagonal() * svd.matrixU().transpose();
}

}  // namespace

// -- Allocator.with_matrix: Allocator.__init__'s arrays ----------------------------------------------
void Allocator::set_matrix(const Matrix6x &matrix, const VectorX &lower, const VectorX &upper,
                           const FinAllocationConstants &constants) {
  const long m = matrix.cols();
  limits_.matrix = matrix;
  limits_.lower = lower;
  limits_.upper = upper;
  limits_.at_lower.resize(m);
  limits_.at_upper.resize(m);
  limits_.active.resize(m);
  for (long i = 0; i < m; ++i) {
    const double span = std::isfinite(upper[i] - lower[i]) ? upper[i] - lower[i] : 1.0;
    limits_.at_lower[i] = lower[i] + constants.at_limit * span;
    limits_.at_upper[i] = upper[i] - constants.at_limit * span;
    limits_.active[i] = upper[i] > lower[i];
  }
}

// -- Allocator.allocate ------------------------------------------------------------------------------
Allocator::Allocator(AllocatorLimits limits) : limits_(std::move(limits)) {}

void Allocator::allocate(const Vector6 &wrench, Command &out) {
  const long m = limits_.lower.size();
  out.thrusts.resize(m);
  free_thrusts(wrench, out.thrusts);
  out.thrusts = out.thrusts.cwiseMax(limits_.lower).cwiseMin(limits_.upper);
  out.realised_wrench.noalias() = limits_.matrix * out.thrusts;
  out.unrealised_wrench = wrench - out.realised_wrench;
  out.saturated.resize(m);
  for (long i = 0; i < m; ++i)
    out.saturated[i] = limits_.active[i] &&
                       (out.thrusts[i] <= limits_.at_lower[i] || out.thrusts[i] >= limits_.at_upper[i]);
}

// -- the pseudo-inverse allocators -------------------------------------------------------------------
PseudoInverseAllocator::PseudoInverseAllocator(AllocatorLimits limits, RowMatrixX pseudo_inverse, bool scaled)
    : Allocator(std::move(limits)), pseudo_inverse_(std::move(pseudo_inverse)), scaled_(scaled) {}

void PseudoInverseAllocator::set_matrix(const Matrix6x &matrix, const VectorX &lower, const VectorX &upper,
                                        const FinAllocationConstants &constants) {
  Allocator::set_matrix(matrix, lower, upper, constants);
  // _PseudoInverse.__init__: the pseudo-inverse over the active columns, zero rows for the others
  std::vector<long> active;
  for (long i = 0; i < matrix.cols(); ++i)
    if (limits_.active[i]) active.push_back(i);
  pseudo_inverse_.setZero(matrix.cols(), 6);
  if (active.empty()) return;
  Eigen::MatrixXd columns(6, static_cast<long>(active.size()));
  for (std::size_t j = 0; j < active.size(); ++j) columns.col(static_cast<long>(j)) = matrix.col(active[j]);
  const RowMatrixX inverse = pseudo_inverse(columns, constants.rank_tolerance);
  for (std::size_t j = 0; j < active.size(); ++j) pseudo_inverse_.row(active[j]) = inverse.row(static_cast<long>(j));
}

void PseudoInverseAllocator::free_thrusts(const Vector6 &wrench, VectorX &out) {
  out.noalias() = pseudo_inverse_ * wrench;
  if (!scaled_) return;
  // a free thrust within round-off of the largest is no thrust (DirectionPreservingScaling._thrusts, with
  // allocation._RANK_TOLERANCE: the sign of a cut column's round-off must not scale the request to 0)
  const double round_off = out.size() == 0 ? 0.0 : FREE_THRUST_ROUND_OFF * out.cwiseAbs().maxCoeff();
  for (long i = 0; i < out.size(); ++i)
    if (std::abs(out[i]) <= round_off) out[i] = 0.0;
  // the largest s in [0, 1] with s * free within the limits (DirectionPreservingScaling._thrusts)
  double room = std::numeric_limits<double>::infinity();
  for (long i = 0; i < out.size(); ++i) {
    if (out[i] > 0) room = std::min(room, limits_.upper[i] / out[i]);
    if (out[i] < 0) room = std::min(room, limits_.lower[i] / out[i]);
  }
  out *= std::min(1.0, room);
}

// -- BoundedLeastSquares -----------------------------------------------------------------------------
struct BoundedLeastSquaresAllocator::Problems {
  Problems(long n, long rank) : nearest(n, 0, 0, true), smallest(n, rank, 0, true) {}
  qp::dense::QP<double> nearest, smallest;
  Eigen::MatrixXd hessian, equality;  // column-major, as ProxQP's MatRef takes them
  VectorX low_box, high_box, g, b, clipped;  // clipped: the first stage's thrusts within the limits
};

BoundedLeastSquaresAllocator::BoundedLeastSquaresAllocator(AllocatorLimits limits, BoundedLeastSquaresArrays arrays)
    : Allocator(std::move(limits)), a_(std::move(arrays)), problems_(7) {
  if (!a_.unlimited) set_up();
}

void BoundedLeastSquaresAllocator::set_up() {
  const long n = a_.weighted.cols(), rank = a_.range_basis.rows();
  std::unique_ptr<Problems> &pair = problems_[static_cast<std::size_t>(rank)];
  if (!pair || pair->nearest.model.dim != n) pair = std::make_unique<Problems>(n, rank);
  current_ = pair.get();
  Problems &p = *current_;
  p.hessian = a_.hessian;
  p.equality = a_.equality;
  p.low_box = limits_.lower / a_.scale;
  p.high_box = limits_.upper / a_.scale;
  const VectorX zeros = VectorX::Zero(n), no_rhs = VectorX::Zero(rank);
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(n, n);
  // BoundedLeastSquares._problems: the same init calls, then the same settings (init sets a pair up anew:
  // ProxQP's setup clears its results and working memory, as a new pair has them)
  p.nearest.init(p.hessian, zeros, std::nullopt, std::nullopt, std::nullopt, std::nullopt, std::nullopt, p.low_box,
                 p.high_box);
  p.smallest.init(identity, zeros, p.equality, no_rhs, std::nullopt, std::nullopt, std::nullopt, p.low_box,
                  p.high_box);
  for (qp::dense::QP<double> *problem : {&p.nearest, &p.smallest}) {
    problem->settings.eps_abs = a_.eps_abs;
    problem->settings.eps_rel = a_.eps_rel;
    problem->settings.max_iter = a_.max_iter;
  }
}

void BoundedLeastSquaresAllocator::set_matrix(const Matrix6x &matrix, const VectorX &lower, const VectorX &upper,
                                              const FinAllocationConstants &constants) {
  Allocator::set_matrix(matrix, lower, upper, constants);
  // BoundedLeastSquares.__init__ with the same weights: the unit of the solved thrusts, the weighted matrix
  // and its pseudo-inverse; the problems wait for a wrench that needs them
  double scale = 0.0;
  bool unlimited = true;
  for (const VectorX *bound : {&lower, &upper})
    for (long i = 0; i < bound->size(); ++i) {
      const double size = std::abs((*bound)[i]);
      if (std::isfinite(size) && size > 0) scale = std::max(scale, size);
      unlimited = unlimited && std::isinf((*bound)[i]);
    }
  a_.scale = scale > 0 ? scale : 1.0;
  a_.unlimited = unlimited;
  a_.weighted = a_.weights.asDiagonal() * matrix;
  a_.minimum_norm = pseudo_inverse(a_.weighted, constants.rank_tolerance);
  rank_tolerance_ = constants.rank_tolerance;
  pending_ = !unlimited;
}

BoundedLeastSquaresAllocator::~BoundedLeastSquaresAllocator() = default;

const VectorX *BoundedLeastSquaresAllocator::solved(bool nearest) {
  Problems &p = *current_;
  qp::dense::QP<double> &problem = nearest ? p.nearest : p.smallest;
  if (nearest)
    problem.update(std::nullopt, p.g, std::nullopt, std::nullopt, std::nullopt, std::nullopt, std::nullopt,
                   std::nullopt, std::nullopt);
  else
    problem.update(std::nullopt, std::nullopt, std::nullopt, p.b, std::nullopt, std::nullopt, std::nullopt,
                   std::nullopt, std::nullopt);
  problem.solve();
  const qp::QPSolverOutput status = problem.results.info.status;
  if (!nearest && status == qp::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE) return nullptr;
  if (status != qp::QPSolverOutput::PROXQP_SOLVED)
    throw AllocationFailed(nearest ? "nearest wrench" : "smallest thrusts", status_name(status),
                           static_cast<long>(problem.results.info.iter));
  return &problem.results.x;
}

void BoundedLeastSquaresAllocator::free_thrusts(const Vector6 &wrench, VectorX &out) {
  const Vector6 weighted_wrench = a_.weights.cwiseProduct(wrench);
  out.noalias() = a_.minimum_norm * weighted_wrench;
  const bool within = ((out.array() >= limits_.lower.array()) && (out.array() <= limits_.upper.array())).all();
  // within the limits the pseudo-inverse solves both bounded stages (allocation.py)
  if (a_.unlimited || within) return;
  if (pending_) {
    // BoundedLeastSquares._problems: the equality B f = w* on range(W B) only, rank rows
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a_.weighted, Eigen::ComputeFullU);
    const VectorX &singular = svd.singularValues();
    long rank = 0;
    for (long i = 0; i < singular.size(); ++i) rank += singular[i] > rank_tolerance_ * singular[0];
    a_.range_basis = svd.matrixU().leftCols(rank).transpose();
    a_.hessian.noalias() = a_.weighted.transpose() * a_.weighted;
    a_.equality.noalias() = a_.range_basis * a_.weighted;
    set_up();
    pending_ = false;
  }
  Problems &p = *current_;
  const Vector6 target = weighted_wrench / a_.scale;
  p.g.noalias() = -(a_.weighted.transpose() * target);
  p.clipped = solved(true)->cwiseMax(p.low_box).cwiseMin(p.high_box);
  const Vector6 reached = a_.weighted * p.clipped;
  p.b.noalias() = a_.range_basis * reached;
  // the second stage only picks the smallest thrusts among those that reach the nearest wrench: where ProxQP
  // reports it infeasible, the first stage's thrusts, which reach it too, are kept (allocation.py; the
  // Python path also warns, once per process)
  const VectorX *smallest = solved(false);
  out = a_.scale * (smallest == nullptr ? p.clipped : *smallest);
}

}  // namespace uvms_native
