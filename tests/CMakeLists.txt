# Test suites: GoogleTest executables run by CTest, one test per case, with
# labels (unit, gpu, golden, stress, badinput, cli, install).
find_package(GTest REQUIRED)
include(GoogleTest)

# hbig_add_suite(name SOURCES ... LIBS ... LABELS ...)
function(hbig_add_suite name)
  cmake_parse_arguments(S "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${S_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main ${S_LIBS} hbig_options)
  target_compile_definitions(${name} PRIVATE
    HBIG_EXE="$<TARGET_FILE:hbig>"
    HBIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HBIG_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 NO_PRETTY_VALUES NO_PRETTY_TYPES)
  # Labels go on after discovery from the list the discovered file defines
  # (${name}_TESTS): passed through gtest_discover_tests's PROPERTIES, a
  # list reaches the tests as its first label only.
  set(labels_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE "${labels_file}"
    "if(${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${S_LABELS}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_file}")
endfunction()

add_subdirectory(hbig)
add_subdirectory(lookup)
add_subdirectory(cli)
add_subdirectory(install)
add_subdirectory(gpu)
add_subdirectory(tracer)
add_subdirectory(decal)
