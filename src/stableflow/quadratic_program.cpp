#include "quadratic_program.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stableflow {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A row counts as violated beyond this (rows are normalized: in the units
// of their variables, pixels or radians).
constexpr double kViolation = 1e-9;
// A direction this small against H^-1 g's own size is no direction: the
// row depends on the active ones.
constexpr double kDependent = 1e-11;

}  // namespace

void SparseRow::add(int i, double v) {
  for (int k = 0; k < terms; ++k) {
    if (index[k] == i) {
      value[k] += v;
      return;
    }
  }
  if (terms < kMaxTerms) {
    index[terms] = i;
    value[terms] = v;
    ++terms;
  }
}

double SparseRow::dot(const Eigen::VectorXd& x) const {
  double s = 0.0;
  for (int k = 0; k < terms; ++k) s += value[k] * x[index[k]];
  return s;
}

void SparseRow::normalize() {
  double norm = 0.0;
  for (int k = 0; k < terms; ++k) norm += value[k] * value[k];
  norm = std::sqrt(norm);
  if (!(norm > 0.0)) return;
  for (int k = 0; k < terms; ++k) value[k] /= norm;
  bound /= norm;
}

bool QuadraticProgram::set_hessian(const Eigen::SparseMatrix<double>& h) {
  // The same pattern with other values (a new frame rate's weights) needs
  // only the numeric factorization.
  const bool same_pattern =
      factored_ && h.isCompressed() && h.rows() == pattern_rows_ &&
      pattern_outer_.size() == static_cast<size_t>(h.outerSize() + 1) &&
      std::equal(pattern_outer_.begin(), pattern_outer_.end(), h.outerIndexPtr()) &&
      pattern_inner_.size() == static_cast<size_t>(h.nonZeros()) &&
      std::equal(pattern_inner_.begin(), pattern_inner_.end(), h.innerIndexPtr());
  if (same_pattern) {
    ldlt_.factorize(h);
  } else {
    ldlt_.compute(h);
    pattern_rows_ = h.rows();
    pattern_outer_.assign(h.outerIndexPtr(), h.outerIndexPtr() + h.outerSize() + 1);
    pattern_inner_.assign(h.innerIndexPtr(), h.innerIndexPtr() + h.nonZeros());
  }
  factored_ = ldlt_.info() == Eigen::Success &&
              (ldlt_.vectorD().array() > 0.0).all();
  n_ = factored_ ? h.rows() : 0;
  return factored_;
}

void QuadraticProgram::solve_h(const SparseRow& row, Eigen::VectorXd& out) {
  // g_ is kept at zero between calls: only the row's few entries are set.
  if (g_.size() != n_) g_.setZero(n_);
  for (int k = 0; k < row.terms; ++k) g_[row.index[k]] += row.value[k];
  out = ldlt_.solve(g_);
  for (int k = 0; k < row.terms; ++k) g_[row.index[k]] = 0.0;
}

void QuadraticProgram::clear_active() {
  for (int r : active_) is_active_[r] = 0;
  active_.clear();
  multiplier_.clear();
  y_.clear();
  schur_.resize(0, 0);
}

void QuadraticProgram::push_active(const SparseRow& row, int r,
                                   double multiplier) {
  const size_t k = active_.size();
  Eigen::MatrixXd grown(k + 1, k + 1);
  grown.topLeftCorner(k, k) = schur_;
  for (size_t a = 0; a < k; ++a) {
    // g_a^T H^-1 g_r, read from the new row's side (symmetric).
    const double v = row.dot(y_[a]);
    grown(a, k) = grown(k, a) = v;
  }
  grown(k, k) = row.dot(y_.back());
  schur_.swap(grown);
  active_.push_back(r);
  multiplier_.push_back(multiplier);
  is_active_[r] = 1;
}

void QuadraticProgram::drop_active(size_t a) {
  const size_t k = active_.size();
  is_active_[active_[a]] = 0;
  active_.erase(active_.begin() + a);
  multiplier_.erase(multiplier_.begin() + a);
  y_.erase(y_.begin() + a);
  Eigen::MatrixXd shrunk(k - 1, k - 1);
  for (size_t i = 0, si = 0; i < k; ++i) {
    if (i == a) continue;
    for (size_t j = 0, sj = 0; j < k; ++j) {
      if (j == a) continue;
      shrunk(si, sj++) = schur_(i, j);
    }
    ++si;
  }
  schur_.swap(shrunk);
}

bool QuadraticProgram::factor_schur() {
  if (active_.empty()) return true;
  schur_ldlt_.compute(schur_);
  if (schur_ldlt_.info() != Eigen::Success) return false;
  // Relative, as the test for a dependent row is: a corner row's entries
  // scale with the turn's weight and can be far below 1.
  const auto& d = schur_ldlt_.vectorD();
  return d.minCoeff() > kDependent * d.maxCoeff();
}

void QuadraticProgram::update_x() {
  x_ = unconstrained_;
  for (size_t a = 0; a < active_.size(); ++a) x_ -= multiplier_[a] * y_[a];
}

bool QuadraticProgram::start_from(const std::vector<SparseRow>& rows,
                                  const std::vector<int>& warm) {
  for (int r : warm) {
    if (r < 0 || static_cast<size_t>(r) >= rows.size() || is_active_[r])
      continue;
    y_.emplace_back();
    solve_h(rows[r], y_.back());
    push_active(rows[r], r, 0.0);
  }
  // The multipliers that make every warm row hold as an equality; the
  // negative ones are dropped, most negative first, until all are >= 0:
  // then x is the minimum over those equalities with valid multipliers,
  // the invariant the dual method keeps.
  while (!active_.empty()) {
    if (!factor_schur()) return false;
    Eigen::VectorXd residual(active_.size());
    for (size_t a = 0; a < active_.size(); ++a)
      residual[a] = rows[active_[a]].dot(unconstrained_) - rows[active_[a]].bound;
    const Eigen::VectorXd lambda = schur_ldlt_.solve(residual);
    Eigen::Index worst;
    if (lambda.minCoeff(&worst) >= 0.0) {
      for (size_t a = 0; a < active_.size(); ++a) multiplier_[a] = lambda[a];
      break;
    }
    drop_active(static_cast<size_t>(worst));
  }
  update_x();
  return true;
}

QuadraticProgram::Status QuadraticProgram::solve(
    const Eigen::VectorXd& b, const std::vector<SparseRow>& rows,
    Eigen::VectorXd& x, const std::vector<int>& warm) {
  steps_ = 0;
  if (!factored_ || b.size() != n_) return Status::kNoHessian;
  clear_active();
  is_active_.assign(rows.size(), 0);
  unconstrained_ = ldlt_.solve(b);
  if (!start_from(rows, warm)) {
    clear_active();
    update_x();
  }

  Eigen::VectorXd y_p, z;
  while (true) {
    // The most violated row (the rows are normalized).
    int p = -1;
    double worst = kViolation;
    for (size_t r = 0; r < rows.size(); ++r) {
      if (is_active_[r]) continue;
      const double v = rows[r].dot(x_) - rows[r].bound;
      if (v > worst) {
        worst = v;
        p = static_cast<int>(r);
      }
    }
    if (p < 0) break;
    const SparseRow& row = rows[p];
    solve_h(row, y_p);
    const double own = row.dot(y_p);
    double multiplier_p = 0.0;
    // Raise row p's multiplier until it holds, dropping the active rows
    // whose multipliers reach zero on the way.
    while (true) {
      if (++steps_ > kMaxSteps) {
        x = x_;
        return Status::kNotConverged;
      }
      const size_t k = active_.size();
      Eigen::VectorXd r(k);
      if (k > 0) {
        Eigen::VectorXd coupling(k);
        for (size_t a = 0; a < k; ++a) coupling[a] = rows[active_[a]].dot(y_p);
        r = schur_ldlt_.solve(coupling);
      }
      z = y_p;
      for (size_t a = 0; a < k; ++a) z -= r[a] * y_[a];
      const double along = row.dot(z);
      const double primal_step = along > kDependent * std::max(own, 1e-300)
                                     ? (row.dot(x_) - row.bound) / along
                                     : kInfinity;
      double dual_step = kInfinity;
      size_t drop = 0;
      for (size_t a = 0; a < k; ++a) {
        // A multiplier rounded below zero gives no negative step.
        const double step = std::max(0.0, multiplier_[a]) / r[a];
        if (r[a] > 0.0 && step < dual_step) {
          dual_step = step;
          drop = a;
        }
      }
      if (primal_step == kInfinity && dual_step == kInfinity) {
        x = x_;
        return Status::kInfeasible;
      }
      const double t = std::min(primal_step, dual_step);
      for (size_t a = 0; a < k; ++a) multiplier_[a] -= t * r[a];
      multiplier_p += t;
      if (primal_step <= dual_step) {
        y_.push_back(y_p);
        push_active(row, p, multiplier_p);
        if (!factor_schur()) {
          x = x_;
          return Status::kNotConverged;
        }
        update_x();
        break;
      }
      x_ -= t * z;
      drop_active(drop);
      if (!factor_schur()) {
        x = x_;
        return Status::kNotConverged;
      }
    }
  }
  x = x_;
  return Status::kSolved;
}

}  // namespace stableflow
