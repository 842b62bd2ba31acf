// The path planner's solve per frame, on a camera path the element measured:
//
//   stableflow-plan-benchmark --stats FILE.csv [--from-width W] [--width W]
//       [--height H] [--rate FPS] [--lookahead S] [--crop C] [--repeat N]
//
// FILE.csv is a stats-file of the element (its measured-x, measured-y and
// measured-angle columns), measured on a clip --from-width pixels wide; the
// path is scaled to --width x --height (the shifts by the ratio of widths),
// and planned frame by frame as the stabilizer does at --lookahead seconds
// (under 1.25 s the camera is taken to stay where the newest frame has it
// up to 1.25 s ahead, as live).  Prints the wall time of each plan (median,
// mean, 99th percentile, largest), the solver's steps, the rows active at
// the solution and the linearisation passes.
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

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> opt;
  for (int i = 1; i + 1 < argc; i += 2) opt[argv[i]] = argv[i + 1];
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

  std::vector<double> ms, steps, active, passes;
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
              "passes: mean %.2f max %.0f\n",
              mean(steps), percentile(steps, 1.0), mean(active),
              percentile(active, 1.0), mean(passes), percentile(passes, 1.0));
  return 0;
}
