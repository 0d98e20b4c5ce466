# `cmake --install` gives a package that another CMake project can use.
add_test(NAME install.consumer_builds_against_the_installed_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer.cmake)
set_tests_properties(install.consumer_builds_against_the_installed_package PROPERTIES
  LABELS install PASS_REGULAR_EXPRESSION "2 lights in range")
