core_tests = [
  'test_physics',
  'test_gaussian',
  'test_estimator',
  'test_border_warp',
  'test_stabilizer',
  'test_synthetic',
  'test_scene_cut',
]
foreach name : core_tests
  exe = executable(name, 'core' / name + '.cpp',
    dependencies : stableflow_core_dep)
  test(name, exe, suite : 'core', timeout : 120)
endforeach

subdir('element')

# The evaluation tool (Python: numpy, OpenCV, matplotlib from Debian).
debian_python = find_program('/usr/bin/python3', required : false)
if debian_python.found()
  test('test_eval', debian_python,
    args : [files('eval/test_eval.py')],
    suite : 'tools', timeout : 300)
endif
