# The `hbig` command-line program.
find_package(nlohmann_json REQUIRED)
add_executable(hbig
  hbig/main.cpp
  hbig/atomic_file.cpp
  hbig/bench_build_cmd.cpp
  hbig/bench_cmd.cpp
  hbig/bench_common.cpp
  hbig/bench_gpu_cmd.cpp
  hbig/bench_render.cpp
  hbig/bench_studies_cmd.cpp
  hbig/bench_stress_cmd.cpp
  hbig/query_cmd.cpp
  hbig/render_cmd.cpp
  hbig/scene_cmd.cpp
  hbig/text_input.cpp)
target_compile_definitions(hbig PRIVATE HBIG_VERSION="${PROJECT_VERSION}")
target_link_libraries(hbig PRIVATE hbig_tracer hbig_test_support CLI11::CLI11 nlohmann_json::nlohmann_json hbig_options)
install(TARGETS hbig RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
