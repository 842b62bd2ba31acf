// The quadratic programme solver against an oracle of its own: on small
// problems every subset of rows is tried as equalities (dense, by OpenCV),
// and the one point that is feasible with non-negative multipliers is the
// optimum of a strictly convex programme.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "check.h"
#include "stableflow/quadratic_program.h"

using namespace stableflow;

namespace {

struct Problem {
  cv::Mat h, b;                 // n x n positive definite, n x 1
  std::vector<SparseRow> rows;  // g^T x <= bound
};

// A random positive definite H (banded, like the planner's), b and `m`
// rows of two or three terms that the origin satisfies and that mostly cut
// the unconstrained minimum off.
Problem random_problem(int n, int m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Problem p;
  p.h = cv::Mat::eye(n, n, CV_64F) * 2.0;
  for (int i = 0; i + 1 < n; ++i) {
    const double v = 0.6 * g(rng) / 3.0;
    p.h.at<double>(i, i + 1) = p.h.at<double>(i + 1, i) = v;
  }
  p.b = cv::Mat(n, 1, CV_64F);
  for (int i = 0; i < n; ++i) p.b.at<double>(i) = 3.0 * g(rng);
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int r = 0; r < m; ++r) {
    SparseRow row;
    const int terms = 2 + r % 2;
    for (int t = 0; t < terms; ++t) row.add(pick(rng), g(rng));
    row.bound = 0.3 * std::fabs(g(rng));  // x = 0 is always feasible
    p.rows.push_back(row);
  }
  return p;
}

Eigen::SparseMatrix<double> sparse(const cv::Mat& h) {
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < h.rows; ++i)
    for (int j = 0; j < h.cols; ++j)
      if (h.at<double>(i, j) != 0.0) t.emplace_back(i, j, h.at<double>(i, j));
  Eigen::SparseMatrix<double> s(h.rows, h.cols);
  s.setFromTriplets(t.begin(), t.end());
  return s;
}

cv::Mat dense_row(const SparseRow& row, int n) {
  cv::Mat g = cv::Mat::zeros(1, n, CV_64F);
  for (int k = 0; k < row.terms; ++k) g.at<double>(row.index[k]) += row.value[k];
  return g;
}

// The optimum by enumeration: for each subset S of rows, the minimum with
// S as equalities (the KKT system solved densely); it is the optimum when
// every row holds and every multiplier is >= 0.  False if none is.
bool brute_force(const Problem& p, cv::Mat& best) {
  const int n = p.h.rows, m = static_cast<int>(p.rows.size());
  for (unsigned mask = 0; mask < (1u << m); ++mask) {
    std::vector<int> set;
    for (int r = 0; r < m; ++r)
      if (mask & (1u << r)) set.push_back(r);
    if (static_cast<int>(set.size()) > n) continue;
    const int k = static_cast<int>(set.size());
    cv::Mat kkt = cv::Mat::zeros(n + k, n + k, CV_64F), rhs(n + k, 1, CV_64F);
    p.h.copyTo(kkt(cv::Rect(0, 0, n, n)));
    p.b.copyTo(rhs.rowRange(0, n));
    for (int a = 0; a < k; ++a) {
      const cv::Mat g = dense_row(p.rows[set[a]], n);
      g.copyTo(kkt(cv::Rect(0, n + a, n, 1)));
      cv::Mat gt = g.t();
      gt.copyTo(kkt(cv::Rect(n + a, 0, 1, n)));
      rhs.at<double>(n + a) = p.rows[set[a]].bound;
    }
    cv::Mat sol;
    if (!cv::solve(kkt, rhs, sol, cv::DECOMP_LU)) continue;  // dependent rows
    bool ok = true;
    for (int a = 0; a < k && ok; ++a) ok = sol.at<double>(n + a) >= -1e-9;
    const cv::Mat x = sol.rowRange(0, n);
    for (int r = 0; r < m && ok; ++r)
      ok = dense_row(p.rows[r], n).dot(x.t()) <= p.rows[r].bound + 1e-9;
    if (ok) {
      best = x.clone();
      return true;
    }
  }
  return false;
}

double worst_difference(const Eigen::VectorXd& x, const cv::Mat& y) {
  double worst = 0.0;
  for (int i = 0; i < y.rows; ++i)
    worst = std::max(worst, std::fabs(x[i] - y.at<double>(i)));
  return worst;
}

Eigen::VectorXd eigen_vector(const cv::Mat& b) {
  Eigen::VectorXd v(b.rows);
  for (int i = 0; i < b.rows; ++i) v[i] = b.at<double>(i);
  return v;
}

}  // namespace

TEST(the_solution_is_the_one_every_subset_of_rows_agrees_on) {
  int constrained = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const Problem p = random_problem(5, 9, seed);
    cv::Mat expected;
    CHECK(brute_force(p, expected));
    QuadraticProgram qp;
    CHECK(qp.set_hessian(sparse(p.h)));
    Eigen::VectorXd x;
    const QuadraticProgram::Status status = qp.solve(eigen_vector(p.b), p.rows, x);
    CHECK(status == QuadraticProgram::Status::kSolved);
    if (status != QuadraticProgram::Status::kSolved) continue;
    const double d = worst_difference(x, expected);
    if (d > 1e-7) std::printf("  seed %u: %.3g from the enumeration\n", seed, d);
    CHECK_LT(d, 1e-7);
    constrained += qp.active().empty() ? 0 : 1;
  }
  std::printf("  %d of 40 problems had rows active\n", constrained);
  CHECK_LT(30, constrained);  // the rows did matter
}

TEST(any_warm_start_finds_the_same_solution) {
  // The last solve's active set, a wrong set, rows out of range: the same
  // optimum from each.
  for (unsigned seed = 41; seed <= 60; ++seed) {
    const Problem p = random_problem(6, 10, seed);
    QuadraticProgram qp;
    CHECK(qp.set_hessian(sparse(p.h)));
    Eigen::VectorXd cold, warm;
    if (qp.solve(eigen_vector(p.b), p.rows, cold) != QuadraticProgram::Status::kSolved)
      continue;
    const std::vector<int> active = qp.active();
    std::vector<int> wrong;
    for (int r = 0; r < 10; ++r)
      if (std::find(active.begin(), active.end(), r) == active.end()) wrong.push_back(r);
    wrong.push_back(-3);
    wrong.push_back(99);
    for (const std::vector<int>* start : {&active, static_cast<const std::vector<int>*>(&wrong)}) {
      CHECK(qp.solve(eigen_vector(p.b), p.rows, warm, *start) ==
            QuadraticProgram::Status::kSolved);
      double d = 0.0;
      for (int i = 0; i < cold.size(); ++i) d = std::max(d, std::fabs(cold[i] - warm[i]));
      CHECK_LT(d, 1e-8);
    }
  }
}

TEST(contradictory_rows_are_reported_infeasible) {
  Problem p = random_problem(3, 0, 7);
  SparseRow up, down;
  up.add(0, 1.0);
  up.bound = -1.0;  // x0 <= -1
  down.add(0, -1.0);
  down.bound = -1.0;  // x0 >= 1
  p.rows = {up, down};
  QuadraticProgram qp;
  CHECK(qp.set_hessian(sparse(p.h)));
  Eigen::VectorXd x;
  CHECK(qp.solve(eigen_vector(p.b), p.rows, x) == QuadraticProgram::Status::kInfeasible);
}

TEST(a_hessian_that_is_not_positive_definite_is_refused) {
  cv::Mat h = cv::Mat::eye(3, 3, CV_64F);
  h.at<double>(2, 2) = -1.0;
  QuadraticProgram qp;
  CHECK(!qp.set_hessian(sparse(h)));
  Eigen::VectorXd x;
  CHECK(qp.solve(Eigen::VectorXd::Zero(3), {}, x) ==
        QuadraticProgram::Status::kNoHessian);
}

TEST_MAIN()
