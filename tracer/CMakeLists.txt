# hbig_tracer: the Embree path tracer's pieces. For now the lookup
# strategies of DESIGN.md §5 and the Embree RAII wrappers.
add_library(hbig_tracer STATIC
  embree/embree.cpp
  lookup/lookup.cpp
  lookup/lookup_brute.cpp
  lookup/lookup_embree.cpp
  lookup/lookup_grid.cpp
  lookup/lookup_hbig.cpp)
target_include_directories(hbig_tracer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hbig_tracer PUBLIC hbig::cpu embree TBB::tbb PRIVATE hbig_options)
