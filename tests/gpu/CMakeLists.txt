# GPU builder suites. hbig_gpu_unit_tests needs no device (the integer-exact
# Morton scale against the CPU's division). hbig_gpu_tests runs on a Vulkan
# device with the Khronos validation layer on and fails on any message; it
# skips only with HBIG_ALLOW_NO_VULKAN=1.
find_package(nlohmann_json REQUIRED)

hbig_add_suite(hbig_gpu_unit_tests
  SOURCES morton_scale_test.cpp
  LIBS hbig::gpu
  LABELS unit)
target_include_directories(hbig_gpu_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/hbig_gpu/shaders)

hbig_add_suite(hbig_gpu_tests
  SOURCES gpu_fixture.cpp gpu_build_test.cpp gpu_cli_test.cpp
  LIBS hbig::gpu hbig_test_support
  LABELS gpu)
target_include_directories(hbig_gpu_tests PRIVATE ${PROJECT_SOURCE_DIR}/hbig_gpu/src)
target_link_libraries(hbig_gpu_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(hbig_gpu_tests hbig)
