# The `hbig` command-line program. The studies of `hbig bench` are globbed:
# a new one is a file under hbig/bench/ plus its row in hbig/bench/bench.cpp.
find_package(nlohmann_json REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hbig/bench/*.cpp)
add_executable(hbig
  hbig/main.cpp
  hbig/lookup_options.cpp
  hbig/option_checks.cpp
  hbig/query_cmd.cpp
  hbig/render_cmd.cpp
  hbig/farm_cmd.cpp
  hbig/scene_cmd.cpp
  hbig/text_input.cpp
  ${bench_sources})
target_include_directories(hbig PRIVATE hbig)
target_compile_definitions(hbig PRIVATE HBIG_VERSION="${PROJECT_VERSION}")
target_link_libraries(hbig PRIVATE hbig_tracer hbig_room CLI11::CLI11 nlohmann_json::nlohmann_json hbig_options)
set_target_properties(hbig PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}/hbig")
install(TARGETS hbig RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
