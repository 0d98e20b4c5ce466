find_package(nlohmann_json REQUIRED)
hbig_add_suite(hbig_cli_tests
  SOURCES test_query_cli.cpp test_bench_cli.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS "cli;badinput")
add_dependencies(hbig_cli_tests hbig)
hbig_add_suite(hbig_bench_studies_tests
  SOURCES test_bench_studies_cli.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS "cli;bench")
add_dependencies(hbig_bench_studies_tests hbig)
