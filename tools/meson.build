synthetic_eval = executable('stableflow-synthetic-eval', 'synthetic_eval.cpp',
  dependencies : stableflow_core_dep)
