// A minimal test runner for the core: each TEST registers itself, CHECK
// records a failure with its location and goes on, main() runs them all and
// exits non-zero when any check failed.
#pragma once

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace check {

struct Test {
  const char* name;
  std::function<void()> body;
};

inline std::vector<Test>& registry() {
  static std::vector<Test> tests;
  return tests;
}

inline int& failures() {
  static int count = 0;
  return count;
}

struct Registrar {
  Registrar(const char* name, std::function<void()> body) {
    registry().push_back({name, std::move(body)});
  }
};

inline void fail(const char* file, int line, const std::string& what) {
  std::printf("  FAILED %s:%d: %s\n", file, line, what.c_str());
  ++failures();
}

inline int run_all() {
  int failed_tests = 0;
  for (const Test& t : registry()) {
    const int before = failures();
    t.body();
    const bool ok = failures() == before;
    std::printf("%s %s\n", ok ? "ok  " : "FAIL", t.name);
    if (!ok) ++failed_tests;
  }
  std::printf("%d passed, %d failed\n",
              static_cast<int>(registry().size()) - failed_tests, failed_tests);
  return failed_tests == 0 ? 0 : 1;
}

}  // namespace check

#define TEST(name)                                               \
  static void name();                                            \
  static check::Registrar name##_registrar(#name, name);         \
  static void name()

#define CHECK(cond)                                              \
  do {                                                           \
    if (!(cond)) check::fail(__FILE__, __LINE__, #cond);         \
  } while (0)

// |a - b| <= tol, printing both values when it fails.
#define CHECK_NEAR(a, b, tol)                                              \
  do {                                                                     \
    const double check_a_ = (a), check_b_ = (b), check_t_ = (tol);         \
    if (!(std::fabs(check_a_ - check_b_) <= check_t_)) {                   \
      char check_msg_[256];                                                \
      std::snprintf(check_msg_, sizeof check_msg_,                         \
                    "%s = %.6g, %s = %.6g, tolerance %.3g", #a, check_a_,  \
                    #b, check_b_, check_t_);                               \
      check::fail(__FILE__, __LINE__, check_msg_);                         \
    }                                                                      \
  } while (0)

#define CHECK_LT(a, b)                                                     \
  do {                                                                     \
    const double check_a_ = (a), check_b_ = (b);                           \
    if (!(check_a_ < check_b_)) {                                          \
      char check_msg_[256];                                                \
      std::snprintf(check_msg_, sizeof check_msg_, "%s = %.6g, not < %s = %.6g", \
                    #a, check_a_, #b, check_b_);                           \
      check::fail(__FILE__, __LINE__, check_msg_);                         \
    }                                                                      \
  } while (0)

#define TEST_MAIN() \
  int main() { return check::run_all(); }
