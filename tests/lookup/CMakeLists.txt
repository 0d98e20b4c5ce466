# The lookup strategy suites (label unit), one executable per source: every
# strategy of the registry against brute (strategies, stress), the lossy
# embree-anyhit:K (anyhit), and rebuilds into a structure's own memory
# against fresh builds (rebuild). They link the tracer's lookup library.
foreach(topic strategies stress anyhit)
  hbig_add_suite(lookup_${topic}_test
    SOURCES ${topic}_test.cpp
    LIBS hbig_tracer hbig_test_support
    LABELS unit)
endforeach()

# Rebuilds reuse memory: also run under the sanitizers (CI's second step
# takes the badinput label).
hbig_add_suite(lookup_rebuild_test
  SOURCES rebuild_test.cpp
  LIBS hbig_tracer hbig_test_support
  LABELS "unit;badinput")
