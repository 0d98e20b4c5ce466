# hbig_gpu: the Vulkan compute builder of the HBIG (DESIGN.md §4). The
# shaders are compiled to SPIR-V by glslangValidator at build time and
# embedded as uint32 arrays; the grid is read back into hbig::Grid.
find_program(HBIG_GLSLANG glslangValidator REQUIRED)

set(HBIG_SHADERS
  centroid_bounds morton_scale morton
  sort_count sort_scan sort_scatter
  ranges bitmask_sweep bitmask_paper hierarchy)

set(shader_dir ${CMAKE_CURRENT_SOURCE_DIR}/shaders)
set(spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${spv_dir})
set(spv_headers "")
foreach(s IN LISTS HBIG_SHADERS)
  # kSpv + UpperCamel name, e.g. sort_scan -> kSpvSortScan.
  string(REPLACE "_" ";" parts ${s})
  set(var kSpv)
  foreach(p IN LISTS parts)
    string(SUBSTRING ${p} 0 1 first)
    string(TOUPPER ${first} first)
    string(SUBSTRING ${p} 1 -1 rest)
    string(APPEND var ${first}${rest})
  endforeach()
  set(out ${spv_dir}/${s}.spv.h)
  add_custom_command(OUTPUT ${out}
    COMMAND ${HBIG_GLSLANG} -V --target-env vulkan1.1 -I${PROJECT_SOURCE_DIR}/hbig_cpu/include -I${shader_dir}
            --vn ${var} --depfile ${out}.d -o ${out} ${shader_dir}/${s}.comp > /dev/null
    DEPENDS ${shader_dir}/${s}.comp
    DEPFILE ${out}.d
    COMMENT "glslangValidator ${s}.comp"
    VERBATIM)
  list(APPEND spv_headers ${out})
endforeach()
add_custom_target(hbig_gpu_shaders DEPENDS ${spv_headers})

add_library(hbig_gpu STATIC
  src/context.cpp
  src/builder.cpp
  src/shaders.cpp)
add_library(hbig::gpu ALIAS hbig_gpu)
add_dependencies(hbig_gpu hbig_gpu_shaders)
set_target_properties(hbig_gpu PROPERTIES EXPORT_NAME gpu OUTPUT_NAME hbig_gpu)
target_include_directories(hbig_gpu
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/shaders ${spv_dir})
target_compile_features(hbig_gpu PUBLIC cxx_std_20)
target_link_libraries(hbig_gpu PRIVATE $<BUILD_INTERFACE:hbig_options> PUBLIC hbig::cpu Vulkan::Vulkan)

install(TARGETS hbig_gpu EXPORT hbigTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hbig DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
