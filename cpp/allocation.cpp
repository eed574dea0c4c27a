// One concern: the thrust allocators (actuation.hpp), as uvms_pin/actuation/allocation.py computes them; the
// bounded least squares on ProxQP's dense C++ API (header-only, from the proxsuite wheel's cmeel prefix),
// without its vectorised (simde) build: the Python path loads ProxSuite's baseline build too (allocation.py).
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include <proxsuite/proxqp/dense/dense.hpp>

#include "actuation.hpp"

namespace uvms_native {

namespace qp = proxsuite::proxqp;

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

}  // namespace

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

void PseudoInverseAllocator::free_thrusts(const Vector6 &wrench, VectorX &out) {
  out.noalias() = pseudo_inverse_ * wrench;
  if (!scaled_) return;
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
    : Allocator(std::move(limits)), a_(std::move(arrays)) {
  if (a_.unlimited) return;
  const long n = a_.weighted.cols(), rank = a_.range_basis.rows();
  problems_ = std::make_unique<Problems>(n, rank);
  Problems &p = *problems_;
  p.hessian = a_.hessian;
  p.equality = a_.equality;
  p.low_box = limits_.lower / a_.scale;
  p.high_box = limits_.upper / a_.scale;
  const VectorX zeros = VectorX::Zero(n), no_rhs = VectorX::Zero(rank);
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(n, n);
  // BoundedLeastSquares._problems: the same init calls, then the same settings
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

BoundedLeastSquaresAllocator::~BoundedLeastSquaresAllocator() = default;

const VectorX *BoundedLeastSquaresAllocator::solved(bool nearest) {
  Problems &p = *problems_;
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
  Problems &p = *problems_;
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
