# hbig_test_support: test data shared by the test suites (tests/hbig,
# tests/gpu, tests/lookup) and by the `hbig bench` studies: the light-like
# room, the DESIGN.md §3 predicate and its probe points, the stress scenes.
# It links hbig::cpu only. The top-level CMakeLists.txt adds this folder
# whether or not the tests are built (HBIG_BUILD_TESTS), since the hbig
# program links it too. Include as "support/room_util.h".
add_library(hbig_test_support STATIC
  candidates_util.h
  room_util.cpp room_util.h
  stress_util.cpp stress_util.h)
target_include_directories(hbig_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(hbig_test_support PUBLIC hbig::cpu PRIVATE hbig_options)
