# The sanitized build's own check (HBIG_SANITIZE only, label sanitize, run by
# tools/test_asan.sh): LeakSanitizer still reports a leak of the program's
# after a GPU build, and not the memory lavapipe leaves at vkDestroyInstance.
if(NOT HBIG_SANITIZE)
  return()
endif()

add_executable(sanitize_leak_probe leak_probe.cpp)
target_link_libraries(sanitize_leak_probe PRIVATE hbig::gpu hbig_options)

hbig_add_suite(sanitize_leak_test SOURCES leak_test.cpp LABELS sanitize)
target_compile_definitions(sanitize_leak_test PRIVATE HBIG_LEAK_PROBE="$<TARGET_FILE:sanitize_leak_probe>")
add_dependencies(sanitize_leak_test sanitize_leak_probe)
