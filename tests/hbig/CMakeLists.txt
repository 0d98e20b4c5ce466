hbig_add_suite(hbig_cpu_tests
  SOURCES test_anyhit.cpp test_candidates.cpp test_layout.cpp test_stress.cpp
  LIBS hbig_tracer hbig_test_support
  LABELS unit)
