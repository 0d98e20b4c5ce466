# The lookup strategy suites (label unit), one executable per source: every
# strategy of the registry against brute (strategies, stress) and the lossy
# embree-anyhit:K (anyhit). They link the tracer's lookup library.
foreach(topic strategies stress anyhit)
  hbig_add_suite(lookup_${topic}_test
    SOURCES ${topic}_test.cpp
    LIBS hbig_tracer hbig_test_support
    LABELS unit)
endforeach()
