# The include direction of DESIGN.md §2 (a script over the sources).
add_test(NAME Layering.IncludesRunOnlyDownward
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(Layering.IncludesRunOnlyDownward PROPERTIES LABELS unit)
