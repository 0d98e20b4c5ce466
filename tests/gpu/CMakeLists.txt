# GPU builder suites, one executable per source. gpu_morton_scale_test
# (label unit) needs no device: the integer-exact Morton scale against the
# CPU's division. gpu_build_test and gpu_cli_test (label gpu) run on a Vulkan
# device with the Khronos validation layer on and fail on any message; they
# skip only with HBIG_ALLOW_NO_VULKAN=1.
find_package(nlohmann_json REQUIRED)

hbig_add_suite(gpu_morton_scale_test
  SOURCES morton_scale_test.cpp
  LIBS hbig::gpu
  LABELS unit)
target_include_directories(gpu_morton_scale_test PRIVATE ${PROJECT_SOURCE_DIR}/hbig_gpu/shaders)

# The shared validated context and the CPU-mirror comparison.
add_library(gpu_fixture STATIC gpu_fixture.cpp gpu_fixture.h)
target_link_libraries(gpu_fixture PUBLIC hbig::gpu hbig_test_support GTest::gtest PRIVATE hbig_options)

hbig_add_suite(gpu_build_test
  SOURCES build_test.cpp
  LIBS gpu_fixture
  LABELS gpu)
# White box: the context's Vulkan device.
target_include_directories(gpu_build_test PRIVATE ${PROJECT_SOURCE_DIR}/hbig_gpu/src)

hbig_add_suite(gpu_cli_test
  SOURCES cli_test.cpp
  LIBS gpu_fixture nlohmann_json::nlohmann_json
  LABELS gpu)
add_dependencies(gpu_cli_test hbig)
