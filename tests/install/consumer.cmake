# Installs the project into a fresh prefix, then configures, builds and runs
# examples/consumer against it with find_package(hbig).
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -P consumer.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
foreach(step
    "${CMAKE_COMMAND};--install;${BUILD_DIR};--prefix;${prefix}"
    "${CMAKE_COMMAND};-S;${SOURCE_DIR}/examples/consumer;-B;${WORK_DIR}/build;-G;Ninja;-DCMAKE_PREFIX_PATH=${prefix}"
    "${CMAKE_COMMAND};--build;${WORK_DIR}/build"
    "${WORK_DIR}/build/consumer")
  execute_process(COMMAND ${step} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step failed (${rc}): ${step}\n${out}\n${err}")
  endif()
endforeach()
if(NOT EXISTS "${prefix}/bin/hbig" OR NOT EXISTS "${prefix}/include/hbig/grid.h")
  message(FATAL_ERROR "install is missing the hbig program or the headers")
endif()
message(STATUS "consumer output:\n${out}")

# The installed program renders, with OpenImageIO loaded from the installed
# plugin (util/image_io.h): its run path is lib/hbig beside it, not the build tree.
file(GLOB plugin "${prefix}/lib*/hbig/libhbig_oiio.so")
if(NOT plugin)
  message(FATAL_ERROR "install is missing the OpenImageIO plugin lib/hbig/libhbig_oiio.so")
endif()
file(READ_ELF "${prefix}/bin/hbig" RUNPATH runpath)
if(NOT runpath MATCHES "^\\$ORIGIN/\\.\\./lib[^:]*/hbig$")
  message(FATAL_ERROR "installed bin/hbig has run path '${runpath}', not $ORIGIN/../lib/hbig")
endif()
set(ENV{HBIG_OIIO_PLUGIN} "")
execute_process(COMMAND "${prefix}/bin/hbig" render "${SOURCE_DIR}/scenes/cornell/cornell.glb" -o "${WORK_DIR}/cornell.exr"
                        --res 16x12 --spp 1 --build cpu --quiet
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS "${WORK_DIR}/cornell.exr")
  message(FATAL_ERROR "installed bin/hbig render failed (${rc}):\n${err}")
endif()
