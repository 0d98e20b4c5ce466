# Decal suites (DESIGN.md §6): loading and validation, blending on a plane
# against closed forms, blend order, bad input, identical images across
# exact strategies with >= 10,000 decals, goldens. Helpers: decal_util on
# top of the tracer suites' library.
hbig_add_test_library(decal_test_support SOURCES decal_util.cpp LIBS tracer_test_support)
hbig_add_suite(decal_load_test SOURCES load_test.cpp LIBS decal_test_support LABELS unit)
hbig_add_suite(decal_render_test SOURCES render_test.cpp LIBS decal_test_support LABELS unit)
# White box: read_decal over simdjson DOM elements.
find_package(simdjson REQUIRED)
hbig_add_suite(decal_badinput_test SOURCES badinput_test.cpp LIBS decal_test_support simdjson::simdjson LABELS badinput)
hbig_add_suite(decal_identity_test SOURCES identity_test.cpp LIBS decal_test_support LABELS "unit;stress")
hbig_add_suite(decal_golden_test SOURCES golden_test.cpp LIBS decal_test_support LABELS golden)
