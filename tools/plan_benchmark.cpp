// The path planner's solve per frame, on a camera path the element measured:
//
//   stableflow-plan-benchmark --stats FILE.csv [--from-width W] [--width W]
//       [--height H] [--rate FPS] [--lookahead S] [--crop C] [--repeat N]
//       [--fill-allowance A] [--clp]
//
// FILE.csv is a stats-file of the element (its measured-x, measured-y and
// measured-angle columns), measured on a clip --from-width pixels wide; the
// path is scaled to --width x --height (the shifts by the ratio of widths),
// and planned frame by frame as the stabilizer does at --lookahead seconds
// (under 1.25 s the camera is taken to stay where the newest frame has it
// up to 1.25 s ahead, as live; on a file the window's size is planned
// too, as with border=fill).  Prints the wall time of each plan (median,
// mean, 99th percentile, largest), the solver's steps, the rows active at
// the solution and the linearisation passes.  --clp also solves each
// frame's last programme with COIN-OR CLP (its primal simplex for
// quadratic objectives, cold each frame: CLP keeps no basis across
// programmes of a new size and new rows) and prints its time and its
// largest difference from the plan's solution.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "stableflow/path_planner.h"
#include "stableflow/stabilizer.h"

#ifdef HAVE_CLP
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>
#endif

using namespace stableflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Similarity> read_path(const std::string& file, double scale) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::map<std::string, size_t> column;
  {
    std::stringstream header(line);
    std::string name;
    for (size_t i = 0; std::getline(header, name, ','); ++i) column[name] = i;
  }
  const size_t cx = column.at("measured-x"), cy = column.at("measured-y"),
               ca = column.at("measured-angle");
  std::vector<Similarity> path;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream row(line);
    std::string cell;
    while (std::getline(row, cell, ',')) v.push_back(std::atof(cell.c_str()));
    if (v.size() <= std::max({cx, cy, ca})) continue;
    Similarity s;
    s.dx = v[cx] * scale;
    s.dy = v[cy] * scale;
    s.angle = v[ca] * kPi / 180.0;
    path.push_back(s);
  }
  return path;
}

#ifdef HAVE_CLP
struct ClpOutcome {
  bool solved = false;
  double difference = 0.0;  // largest |x_clp - x_plan|
  double excess = 0.0;      // objective above the plan's, relative to its size
  double violation = 0.0;   // largest row violation (px or rad, rows normalized)
};

// Solves the planner's last programme with CLP: min 1/2 x'Hx - b'x, rows.
ClpOutcome solve_with_clp(const PathPlanner& planner) {
  const Eigen::VectorXd& b = planner.last_linear();
  const int n = static_cast<int>(b.size());
  const std::vector<SparseRow>& rows = planner.last_rows();
  CoinPackedMatrix a(false, 0, 0);  // row-ordered
  a.setDimensions(0, n);
  std::vector<double> row_lo, row_hi;
  for (const SparseRow& r : rows) {
    if (r.terms == 0) continue;
    a.appendRow(r.terms, r.index, r.value);
    row_lo.push_back(-COIN_DBL_MAX);
    row_hi.push_back(r.bound);
  }
  std::vector<double> col_lo(n, -COIN_DBL_MAX), col_hi(n, COIN_DBL_MAX), c(n);
  for (int i = 0; i < n; ++i) c[i] = -b[i];
  ClpSimplex model;
  model.setLogLevel(0);
  model.loadProblem(a, col_lo.data(), col_hi.data(), c.data(), row_lo.data(),
                    row_hi.data());
  // CLP takes the Hessian's lower triangle, column-ordered.
  Eigen::SparseMatrix<double> h(n, n);
  const auto& t = planner.last_hessian();
  h.setFromTriplets(t.begin(), t.end());
  std::vector<int> cols, rws;
  std::vector<double> vals;
  for (int k = 0; k < h.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(h, k); it; ++it)
      if (it.row() >= it.col()) {
        cols.push_back(static_cast<int>(it.col()));
        rws.push_back(static_cast<int>(it.row()));
        vals.push_back(it.value());
      }
  CoinPackedMatrix q(true, rws.data(), cols.data(), vals.data(),
                     static_cast<CoinBigIndex>(vals.size()));
  model.loadQuadraticObjective(q);
  model.primal();
  ClpOutcome o;
  o.solved = model.status() == 0;
  if (!o.solved) return o;
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x[i] = model.primalColumnSolution()[i];
  const Eigen::VectorXd& mine = planner.last_solution();
  auto f = [&](const Eigen::VectorXd& v) { return 0.5 * v.dot(h * v) - b.dot(v); };
  o.difference = (x - mine).cwiseAbs().maxCoeff();
  o.excess = (f(x) - f(mine)) / std::max(1.0, std::fabs(f(mine)));
  for (const SparseRow& r : rows) o.violation = std::max(o.violation, r.dot(x) - r.bound);
  return o;
}
#endif

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> opt;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    if (key == "--clp") {
      opt[key] = "1";
    } else if (i + 1 < argc) {
      opt[key] = argv[++i];
    }
  }
  auto num = [&](const char* k, double d) {
    return opt.count(k) ? std::atof(opt[k].c_str()) : d;
  };
  if (!opt.count("--stats")) {
    std::fprintf(stderr, "usage: %s --stats FILE.csv [--from-width W] [--width W] "
                 "[--height H] [--rate FPS] [--lookahead S] [--crop C] [--repeat N]\n",
                 argv[0]);
    return 2;
  }
  const int width = static_cast<int>(num("--width", 1280));
  const int height = static_cast<int>(num("--height", 720));
  const double rate = num("--rate", 30.0), lookahead = num("--lookahead", 2.0);
  const int repeat = static_cast<int>(num("--repeat", 1));
  const std::vector<Similarity> path =
      read_path(opt["--stats"], width / num("--from-width", width));
  const size_t ahead = static_cast<size_t>(std::lround(lookahead * rate));
  const size_t predicted =
      lookahead < 1.25 ? static_cast<size_t>(std::ceil(1.25 * rate - ahead)) : 0;
  PlannerSettings s;
  s.crop = num("--crop", 0.2);
  s.cutoff_hz = 0.25;
  s.max_angle = 45.0 * kPi / 180.0;
  // As the element's default (border=fill).
  s.fill_allowance = num("--fill-allowance", StabilizerSettings().fill_allowance);
  // As the element at border=fill: the window's size planned on a file.
  s.plan_zoom = predicted == 0;

  const bool clp = opt.count("--clp") > 0;
  std::vector<double> ms, steps, active, passes, clp_ms, clp_difference,
      clp_excess, clp_violation;
  int clp_failed = 0, unsolved = 0;
  for (int r = 0; r < repeat; ++r) {
    PathPlanner planner(width, height);
    std::vector<Similarity> window, past;
    for (size_t i = 0; i < path.size(); ++i) {
      const size_t end = std::min(path.size(), i + ahead + 1);
      window.assign(path.begin() + i, path.begin() + end);
      if (end < path.size()) window.resize(window.size() + predicted, window.back());
      const auto start = std::chrono::steady_clock::now();
      const Similarity f = planner.plan(window, past, rate, s)[0];
      ms.push_back(std::chrono::duration<double, std::milli>(
                       std::chrono::steady_clock::now() - start).count());
      steps.push_back(planner.steps());
      active.push_back(static_cast<double>(planner.active_rows()));
      passes.push_back(planner.passes());
      unsolved += planner.solved() ? 0 : 1;
      if (clp) {
#ifdef HAVE_CLP
        const auto clp_start = std::chrono::steady_clock::now();
        const ClpOutcome o = solve_with_clp(planner);
        clp_ms.push_back(std::chrono::duration<double, std::milli>(
                             std::chrono::steady_clock::now() - clp_start).count());
        if (o.solved) {
          clp_difference.push_back(o.difference);
          clp_excess.push_back(o.excess);
          clp_violation.push_back(o.violation);
        } else {
          ++clp_failed;
        }
#endif
      }
      past.push_back(f);
      if (past.size() > 2) past.erase(past.begin());
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return s / std::max<size_t>(v.size(), 1);
  };
  std::printf("%dx%d, %.2f s ahead (%zu frames held, %zu predicted), %zu frames x %d\n",
              width, height, lookahead, ahead + 1, predicted, path.size(), repeat);
  std::printf("plan ms: median %.3f mean %.3f p99 %.3f max %.3f\n",
              percentile(ms, 0.5), mean(ms), percentile(ms, 0.99),
              percentile(ms, 1.0));
  std::printf("steps: mean %.1f max %.0f; active rows: mean %.1f max %.0f; "
              "passes: mean %.2f max %.0f; not solved: %d\n",
              mean(steps), percentile(steps, 1.0), mean(active),
              percentile(active, 1.0), mean(passes), percentile(passes, 1.0),
              unsolved);
  if (clp && clp_ms.empty()) {
    std::printf("CLP: not built in (coinor-libclp-dev missing at configure time)\n");
  } else if (clp) {
    int worse = 0;
    for (size_t i = 0; i < clp_excess.size(); ++i)
      worse += clp_excess[i] > 1e-6 || clp_violation[i] > 1e-6;
    std::printf("CLP, the same programmes: ms median %.3f mean %.3f p99 %.3f max %.3f\n",
                percentile(clp_ms, 0.5), mean(clp_ms), percentile(clp_ms, 0.99),
                percentile(clp_ms, 1.0));
    if (!clp_excess.empty())
      std::printf("CLP: %zu solved, %d not; worse than the plan (objective higher or "
                  "a row broken) on %d; largest row broken by %.3g, largest "
                  "difference %.3g\n",
                  clp_excess.size(), clp_failed, worse, percentile(clp_violation, 1.0),
                  percentile(clp_difference, 1.0));
  }
  return 0;
}
