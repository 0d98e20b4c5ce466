# hbig_test_support: test data shared by the test suites (tests/hbig,
# tests/gpu, tests/lookup): the DESIGN.md §3 predicate and its probe points,
# the stress scenes, and the light-like room (scenegen/room.h, the hbig_room
# library the hbig program's benchmarks use too). It links hbig::cpu and
# hbig_room only; the hbig program links none of it. Include as
# "support/stress_util.h".
add_library(hbig_test_support STATIC
  candidates_util.h
  stress_util.cpp stress_util.h)
target_include_directories(hbig_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(hbig_test_support PUBLIC hbig::cpu hbig_room PRIVATE hbig_options)
