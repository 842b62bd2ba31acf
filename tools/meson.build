synthetic_eval = executable('stableflow-synthetic-eval', 'synthetic_eval.cpp',
  dependencies : stableflow_core_dep)
make_clip = executable('stableflow-make-clip', 'make_clip.cpp',
  dependencies : stableflow_core_dep)
# OpenCV's videostab (from the contrib modules Debian ships) as a peer for
# the benchmark.
if meson.get_compiler('cpp').has_header('opencv2/videostab.hpp',
    dependencies : opencv_dep)
  videostab_peer = executable('stableflow-videostab-peer', 'videostab_peer.cpp',
    dependencies : opencv_dep)
endif
# The warp alone beside OpenCV's warpAffine (docs/benchmarks.md).
warp_benchmark = executable('stableflow-warp-benchmark', 'warp_benchmark.cpp',
  dependencies : stableflow_core_dep)
# The path planner's solve per frame on a measured path (docs/algorithm.md).
# With COIN-OR CLP (coinor-libclp-dev) it also times CLP on the same
# programmes: the comparison behind the solver's choice.
clp_dep = dependency('clp', required : false)
plan_benchmark = executable('stableflow-plan-benchmark', 'plan_benchmark.cpp',
  dependencies : [stableflow_core_dep, clp_dep],
  cpp_args : clp_dep.found() ? ['-DHAVE_CLP'] : [])
