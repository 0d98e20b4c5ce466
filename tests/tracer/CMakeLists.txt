# Path tracer suites: scene loading and bad input, the integrator against
# closed forms, determinism across strategies, threads and crops, normal maps.
hbig_add_suite(tracer_scene_test SOURCES scene_test.cpp tracer_test_util.cpp
  LIBS hbig_tracer LABELS unit)
hbig_add_suite(tracer_badinput_test SOURCES badinput_test.cpp tracer_test_util.cpp
  LIBS hbig_tracer LABELS badinput)
hbig_add_suite(tracer_render_test SOURCES render_test.cpp tracer_test_util.cpp
  LIBS hbig_tracer LABELS "unit")
add_dependencies(tracer_scene_test hbig)
add_dependencies(tracer_badinput_test hbig)
add_dependencies(tracer_render_test hbig)
hbig_add_suite(tracer_golden_test SOURCES golden_test.cpp golden_util.cpp tracer_test_util.cpp
  LIBS hbig_tracer LABELS golden)
hbig_add_suite(tracer_normal_map_test SOURCES normal_map_test.cpp tracer_test_util.cpp
  LIBS hbig_tracer LABELS unit)
hbig_add_suite(tracer_quilt_test SOURCES quilt_test.cpp tracer_test_util.cpp
  LIBS hbig_tracer LABELS unit)
add_dependencies(tracer_quilt_test hbig)
