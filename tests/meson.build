core_tests = [
  'test_physics',
  'test_gaussian',
  'test_estimator',
  'test_border_warp',
  'test_stabilizer',
  'test_synthetic',
]
foreach name : core_tests
  exe = executable(name, 'core' / name + '.cpp',
    dependencies : stableflow_core_dep)
  test(name, exe, suite : 'core', timeout : 120)
endforeach

subdir('element')
