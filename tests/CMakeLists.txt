# Test suites: GoogleTest executables run by CTest, one test per case, with
# labels (unit, gpu, golden, stress, badinput, cli, install; sanitize in
# sanitized builds only).
find_package(GTest REQUIRED)
include(GoogleTest)

# What every test executable and test helper library is compiled with: the
# hbig program to run, the source tree, and a folder for temporary files.
function(hbig_test_definitions target)
  target_compile_definitions(${target} PRIVATE
    HBIG_EXE="$<TARGET_FILE:hbig>"
    HBIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HBIG_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
endfunction()

# hbig_add_test_library(name SOURCES ... LIBS ...): helpers shared by suites.
function(hbig_add_test_library name)
  cmake_parse_arguments(S "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} STATIC ${S_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC GTest::gtest ${S_LIBS} PRIVATE hbig_options)
  hbig_test_definitions(${name})
endfunction()

# hbig_add_suite(name SOURCES ... LIBS ... LABELS ...)
# Naming: tests/<folder>/<topic>_test.cpp builds <folder>_<topic>_test;
# helpers are <topic>_util.{h,cpp} (or a fixture), gathered in a library.
function(hbig_add_suite name)
  cmake_parse_arguments(S "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${S_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main ${S_LIBS} hbig_options)
  hbig_test_definitions(${name})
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
add_subdirectory(farm)
add_subdirectory(decal)
add_subdirectory(layering)
add_subdirectory(sanitize)
