# The HBIG suites (label unit), one executable per source: hand-worked
# layouts, the DESIGN.md §3 predicate, numerical stress. They link hbig::cpu
# and the test data of tests/support only, nothing of the tracer.
foreach(topic layout candidates stress)
  hbig_add_suite(hbig_${topic}_test
    SOURCES ${topic}_test.cpp
    LIBS hbig::cpu hbig_test_support
    LABELS unit)
endforeach()
