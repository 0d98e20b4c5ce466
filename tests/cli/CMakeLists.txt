# The hbig program end to end, one executable per topic: <topic>_test.cpp
# builds cli_<topic>_test.
find_package(nlohmann_json REQUIRED)

# cli_suite(TOPIC LABELS): the suite of TOPIC, which runs the hbig program.
function(cli_suite topic labels)
  hbig_add_suite(cli_${topic}_test SOURCES ${topic}_test.cpp LIBS nlohmann_json::nlohmann_json LABELS "${labels}")
  add_dependencies(cli_${topic}_test hbig)
endfunction()

cli_suite(query "cli;badinput")
cli_suite(bench "cli;badinput")
cli_suite(bench_studies "cli;bench")
cli_suite(options "cli;badinput")
