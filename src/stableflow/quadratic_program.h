// A convex quadratic programme with a sparse positive definite Hessian and
// sparse linear inequalities: the form of the path planner's problem.
#pragma once

#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace stableflow {

// One inequality  sum_k value[k] x[index[k]] <= bound  with a few terms: a
// crop window's corner involves one frame's parameters only.
struct SparseRow {
  static constexpr int kMaxTerms = 4;
  int index[kMaxTerms] = {0, 0, 0, 0};
  double value[kMaxTerms] = {0.0, 0.0, 0.0, 0.0};
  int terms = 0;
  double bound = 0.0;

  void add(int i, double v);
  double dot(const Eigen::VectorXd& x) const;
  // Scales the row to unit length, so that its violation reads in the units
  // of its variables.
  void normalize();
};

//   minimise  1/2 x^T H x - b^T x   subject to  every row: g^T x <= bound
//
// by the dual active-set method of Goldfarb and Idnani (1983): from the
// unconstrained minimum, the most violated row is added to the active set
// (dropping any whose multiplier would turn negative) until none is
// violated.  Every step is exact and the method ends in finitely many; it
// needs no feasible start.  H is factored once by Eigen's SimplicialLDLT
// and kept while the same matrix is given; the active rows' Schur
// complement G H^-1 G^T is small and dense.
class QuadraticProgram {
 public:
  enum class Status { kSolved, kInfeasible, kNotConverged, kNoHessian };

  // Factors H; false (and no Hessian) if it is not positive definite.
  bool set_hessian(const Eigen::SparseMatrix<double>& h);
  bool has_hessian() const { return factored_; }

  // Solves for x.  `warm`: rows to start active with (typically the last
  // solve's active set, renumbered); those whose multipliers come out
  // negative are dropped first, so any set is a valid start.
  Status solve(const Eigen::VectorXd& b, const std::vector<SparseRow>& rows,
               Eigen::VectorXd& x, const std::vector<int>& warm = {});

  // The rows active at the solution, and the steps the last solve took.
  const std::vector<int>& active() const { return active_; }
  int steps() const { return steps_; }

  static constexpr int kMaxSteps = 2000;

 private:
  void clear_active();
  // Adds row `r` (its H^-1 g in y_) to the active set, or drops entry `a`.
  void push_active(const SparseRow& row, int r, double multiplier);
  void drop_active(size_t a);
  bool factor_schur();
  // Starts from `warm` as equalities; false if they are not independent.
  bool start_from(const std::vector<SparseRow>& rows,
                  const std::vector<int>& warm);
  void solve_h(const SparseRow& row, Eigen::VectorXd& out);
  void update_x();

  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool factored_ = false;
  Eigen::Index n_ = 0;
  // The sparsity pattern last analysed.
  Eigen::Index pattern_rows_ = -1;
  std::vector<int> pattern_outer_, pattern_inner_;

  Eigen::VectorXd unconstrained_, x_, g_;
  std::vector<int> active_;
  std::vector<double> multiplier_;
  std::vector<Eigen::VectorXd> y_;  // H^-1 g of each active row
  Eigen::MatrixXd schur_;           // G_A H^-1 G_A^T
  Eigen::LDLT<Eigen::MatrixXd> schur_ldlt_;
  std::vector<char> is_active_;
  int steps_ = 0;
};

}  // namespace stableflow
