core_sources = files(
  'stableflow/area_resize.cpp',
  'stableflow/border.cpp',
  'stableflow/corner_search.cpp',
  'stableflow/denoise.cpp',
  'stableflow/fast_warp.cpp',
  'stableflow/frame_clock.cpp',
  'stableflow/gaussian_window.cpp',
  'stableflow/motion_estimator.cpp',
  'stableflow/fixed_camera_estimator.cpp',
  'stableflow/noise.cpp',
  'stableflow/path_planner.cpp',
  'stableflow/quadratic_program.cpp',
  'stableflow/scene_cut.cpp',
  'stableflow/still_camera_cue.cpp',
  'stableflow/shake.cpp',
  'stableflow/spring_damper.cpp',
  'stableflow/stabilizer.cpp',
  'stableflow/synthetic_eval.cpp',
  'stableflow/synthetic_scene.cpp',
  'stableflow/virtual_camera.cpp',
  'stableflow/warper.cpp',
)

# The algorithm core: OpenCV and Eigen, no GStreamer types.
stableflow_core = static_library('stableflow-core', core_sources,
  dependencies : [opencv_dep, eigen_dep],
  pic : true)

stableflow_core_dep = declare_dependency(
  link_with : stableflow_core,
  include_directories : include_directories('.'),
  dependencies : [opencv_dep, eigen_dep])
