# The include direction of DESIGN.md §2, checked on the sources: modules
# tools -> tracer -> hbig_gpu -> hbig_cpu, and inside tracer/ each folder
# includes only itself and the folders below it in this order (bottom first):
#   util embree scene shading lookup lights decal render output scenegen
# Run: cmake -DSOURCE_DIR=<repo> -P check_layering.cmake (fails listing every
# include that runs upwards).
cmake_minimum_required(VERSION 3.25)
set(tracer_layers util embree scene shading lookup lights decal render output scenegen)
set(violations "")

function(check_file file allowed_regex forbidden_regex what)
  file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include")
  foreach(line IN LISTS lines)
    if(forbidden_regex AND line MATCHES "${forbidden_regex}")
      list(APPEND violations "${file}: ${what}: ${line}")
    endif()
    if(allowed_regex AND line MATCHES "#[ \t]*include[ \t]*\"([a-z_]+)/")
      set(folder "${CMAKE_MATCH_1}")
      if(NOT folder MATCHES "${allowed_regex}")
        list(APPEND violations "${file}: includes ${folder}/ from above: ${line}")
      endif()
    endif()
  endforeach()
  set(violations "${violations}" PARENT_SCOPE)
endfunction()

# Modules: hbig_cpu knows nothing of the GPU builder or the tracer; hbig_gpu nothing of the tracer.
file(GLOB_RECURSE cpu_sources "${SOURCE_DIR}/hbig_cpu/*.h" "${SOURCE_DIR}/hbig_cpu/*.cpp")
foreach(f IN LISTS cpu_sources)
  check_file("${f}" "" "hbig/gpu\\.h|vulkan|embree|\"(lookup|lights|shading|render|scene|decal|output|util|embree|scenegen)/" "hbig_cpu must not include it")
endforeach()
file(GLOB_RECURSE gpu_sources "${SOURCE_DIR}/hbig_gpu/*.h" "${SOURCE_DIR}/hbig_gpu/*.cpp")
foreach(f IN LISTS gpu_sources)
  check_file("${f}" "" "embree|\"(lookup|lights|shading|render|scene|decal|output|util|embree|scenegen)/" "hbig_gpu must not include the tracer")
endforeach()

# The shipped program and the library link no test code: nothing under tools/
# or tracer/ includes the test-support headers (tests/support).
file(GLOB_RECURSE shipped_sources "${SOURCE_DIR}/tools/*.h" "${SOURCE_DIR}/tools/*.cpp" "${SOURCE_DIR}/tracer/*.h" "${SOURCE_DIR}/tracer/*.cpp")
foreach(f IN LISTS shipped_sources)
  check_file("${f}" "" "#[ \t]*include[ \t]*\"support/|gtest" "shipped code must not include test code")
endforeach()

# Inside tracer/: only downward.
set(below "")
foreach(layer IN LISTS tracer_layers)
  list(APPEND below "${layer}")
  list(JOIN below "|" allowed)
  file(GLOB layer_sources "${SOURCE_DIR}/tracer/${layer}/*.h" "${SOURCE_DIR}/tracer/${layer}/*.cpp")
  if(NOT layer_sources)
    list(APPEND violations "tracer/${layer}/: the folder is listed but holds no sources")
  endif()
  foreach(f IN LISTS layer_sources)
    check_file("${f}" "^(${allowed})$" "" "")
  endforeach()
endforeach()
# Every tracer folder is placed in the order.
file(GLOB tracer_entries LIST_DIRECTORIES true "${SOURCE_DIR}/tracer/*")
foreach(entry IN LISTS tracer_entries)
  if(IS_DIRECTORY "${entry}")
    get_filename_component(name "${entry}" NAME)
    if(NOT name IN_LIST tracer_layers)
      list(APPEND violations "tracer/${name}/: not placed in the layer order of tests/layering/check_layering.cmake")
    endif()
  endif()
endforeach()

if(violations)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "include direction violated:\n  ${text}")
endif()
message(STATUS "layering: every include runs downward")
