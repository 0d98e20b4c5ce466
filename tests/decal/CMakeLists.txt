# Decal suites (issue 5, DESIGN.md §6): loading and validation, blending on
# a plane against closed forms, blend order, bad input, and identical images
# across exact strategies with >= 10,000 decals. Temporary folders and
# running hbig: the tracer suites' helpers.
set(HBIG_TRACER_TEST_UTIL ${PROJECT_SOURCE_DIR}/tests/tracer/tracer_test_util.cpp)
hbig_add_suite(decal_test SOURCES decal_load_test.cpp decal_render_test.cpp decal_test_util.cpp ${HBIG_TRACER_TEST_UTIL}
  LIBS hbig_tracer LABELS unit)
hbig_add_suite(decal_badinput_test SOURCES decal_badinput_test.cpp decal_test_util.cpp ${HBIG_TRACER_TEST_UTIL}
  LIBS hbig_tracer LABELS badinput)
hbig_add_suite(decal_identity_test SOURCES decal_identity_test.cpp decal_test_util.cpp ${HBIG_TRACER_TEST_UTIL}
  LIBS hbig_tracer LABELS "unit;stress")
add_dependencies(decal_test hbig)
add_dependencies(decal_badinput_test hbig)
foreach(suite decal_test decal_badinput_test decal_identity_test)
  target_include_directories(${suite} PRIVATE ${PROJECT_SOURCE_DIR}/tests/tracer)
endforeach()
hbig_add_suite(decal_golden_test
  SOURCES decal_golden_test.cpp decal_test_util.cpp ${PROJECT_SOURCE_DIR}/tests/tracer/golden_util.cpp ${HBIG_TRACER_TEST_UTIL}
  LIBS hbig_tracer LABELS golden)
target_include_directories(decal_golden_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/tracer)
