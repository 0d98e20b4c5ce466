cmake_minimum_required(VERSION 3.22)
project(hbig VERSION 0.1.0 DESCRIPTION "HBIG many-light path tracer" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HBIG_WERROR "Treat warnings as errors" OFF)
option(HBIG_BUILD_TESTS "Build the test suites" ON)
option(HBIG_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(HBIG_FUZZ "Build the libFuzzer targets in fuzz/ (clang; with HBIG_SANITIZE)" OFF)

include(GNUInstallDirs)

# Warnings and float semantics for every target of the project. The HBIG
# slab and Morton formulas must not be contracted into fused multiply-adds.
add_library(hbig_options INTERFACE)
# -Wno-restrict: GCC 12 at -O3 warns falsely on std::string concatenation (GCC bug 105651).
target_compile_options(hbig_options INTERFACE -Wall -Wextra -Wpedantic -Wno-restrict -ffp-contract=off
  $<$<BOOL:${HBIG_WERROR}>:-Werror>)
if(HBIG_SANITIZE)
  # -Wno-maybe-uninitialized: the sanitizers' instrumentation makes GCC 12 warn
  # falsely inside libstdc++ (std::regex, std::function), as GCC's manual warns.
  target_compile_options(hbig_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -Wno-maybe-uninitialized)
  target_link_options(hbig_options INTERFACE -fsanitize=address,undefined)
  # Every executable (hbig, the test suites) gets the default options: a
  # finding exits 99, leaks in third-party libraries are suppressed by name.
  target_sources(hbig_options INTERFACE
    $<$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>:${PROJECT_SOURCE_DIR}/tools/sanitize/defaults.cpp>)
  # defaults.cpp interposes dlclose (it keeps lavapipe loaded: the reason is
  # written there); exported so that the Vulkan loader's calls reach it.
  target_link_options(hbig_options INTERFACE
    $<$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>:LINKER:--export-dynamic-symbol=dlclose>)
  target_compile_definitions(hbig_options INTERFACE
    HBIG_LSAN_SUPPRESSIONS="${PROJECT_SOURCE_DIR}/tools/sanitize/lsan.supp")
endif()

if(HBIG_FUZZ)
  # Coverage for libFuzzer in every library; fuzz/ links the fuzzer's main.
  target_compile_options(hbig_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

# Every program of the build tree finds the OpenImageIO plugin (tracer/,
# util/image_io.h) through its run path; installed, bin/hbig looks in lib/hbig.
list(APPEND CMAKE_BUILD_RPATH ${PROJECT_BINARY_DIR}/tracer)

find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Vulkan REQUIRED)

add_subdirectory(hbig_cpu)
add_subdirectory(hbig_gpu)
add_subdirectory(tracer)
add_subdirectory(tools)
if(HBIG_FUZZ)
  add_subdirectory(fuzz)
endif()

if(HBIG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/support)
  add_subdirectory(tests)
endif()

# CMake package: find_package(hbig) gives hbig::cpu and hbig::gpu.
include(CMakePackageConfigHelpers)
set(HBIG_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/hbig)
install(EXPORT hbigTargets NAMESPACE hbig:: DESTINATION ${HBIG_CMAKE_DIR})
configure_package_config_file(cmake/hbigConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/hbigConfig.cmake
  INSTALL_DESTINATION ${HBIG_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hbigConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hbigConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/hbigConfigVersion.cmake
  DESTINATION ${HBIG_CMAKE_DIR})
