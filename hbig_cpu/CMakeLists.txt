# hbig_cpu: the HBIG (DESIGN.md §3), CPU build ("mirror") and query.
# Depends on TBB only; knows nothing of Vulkan, Embree or the tracer.
add_library(hbig_cpu STATIC src/grid.cpp)
add_library(hbig::cpu ALIAS hbig_cpu)
set_target_properties(hbig_cpu PROPERTIES EXPORT_NAME cpu OUTPUT_NAME hbig_cpu)
target_include_directories(hbig_cpu PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(hbig_cpu PUBLIC cxx_std_20)
# Callers inline the query and the shared formulas: they need no contraction too.
target_compile_options(hbig_cpu PUBLIC -ffp-contract=off)
target_link_libraries(hbig_cpu PRIVATE $<BUILD_INTERFACE:hbig_options> PUBLIC TBB::tbb)

install(TARGETS hbig_cpu EXPORT hbigTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hbig DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
