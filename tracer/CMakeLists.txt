# hbig_tracer: the Embree path tracer as a library (tracer/README.md), its
# folders listed bottom-up in the order they may include each other
# (tests/layering checks it). Lookup strategies are one file each
# (lookup/lookup_NAME.cpp) plus a row of lookup/registry.cpp, and light
# samplers likewise (lights/sampler_NAME.cpp plus a row of
# lights/sampler_registry.cpp), so their sources are found by pattern.
#
# Dependencies: Embree 3, TBB, tinygltf (Debian ships it as a shared
# library), OpenImageIO through pkg-config (DESIGN.md §10: Debian's CMake
# target is broken; linked only into the plugin hbig_oiio, util/image_io.h), glm, nlohmann-json, simdjson (the glTF document's one
# parse, scene/gltf_nodes.h), libwebp, libdraco and libmeshoptimizer (compressed
# images and geometry), and stb's folder for tinygltf.
find_package(TinyGLTF REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(simdjson REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# EXT_texture_webp's images (scene/gltf_file.cpp).
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp)
# KHR_draco_mesh_compression and EXT_meshopt_compression (scene/gltf_compression.cpp):
# libdraco-dev and libmeshoptimizer-dev ship CMake packages. Draco is linked
# from its static archive (draco::draco_static): Debian's libdraco.so bundles
# Draco's transcoder with its own tinygltf and exports those symbols, so in an
# executable that links it before libtinygltf.so, tinygltf::TinyGLTF calls
# reach Draco's copy, of another layout (a crash). From the archive the
# linker takes only the decoder's objects, which hold no tinygltf.
find_package(draco REQUIRED)
find_package(meshoptimizer REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)  # libstb-dev: stbi_info_from_memory for the image budget

file(GLOB strategy_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lookup/lookup_*.cpp)
file(GLOB sampler_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lights/sampler_*.cpp)
# OpenImageIO's one home: a plugin that util/image_io.cpp loads on first use
# (found through the programs' run path: this folder in the build tree,
# lib/hbig when installed), so a process that touches no image does not pay
# for OpenImageIO's 260 libraries at start.
add_library(hbig_oiio MODULE util/oiio_plugin.cpp)
target_include_directories(hbig_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hbig_oiio PRIVATE PkgConfig::OIIO glm::glm hbig_options)
set_target_properties(hbig_oiio PROPERTIES PREFIX "lib" OUTPUT_NAME hbig_oiio CXX_VISIBILITY_PRESET hidden)
install(TARGETS hbig_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/hbig)

# The light-like room of the benchmarks and the test suites (scenegen/room.h):
# a library of its own that needs only the HBIG's types.
add_library(hbig_room STATIC scenegen/room.cpp)
target_include_directories(hbig_room PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hbig_room PUBLIC hbig::cpu PRIVATE hbig_options)

add_library(hbig_tracer STATIC
  util/atomic_file.cpp
  util/image_io.cpp
  util/prefault.cpp
  embree/embree.cpp
  scene/decal.cpp
  scene/decal_gltf.cpp
  scene/gltf_accessor.cpp
  scene/gltf_animation.cpp
  scene/gltf_compression.cpp
  scene/gltf_file.cpp
  scene/gltf_loader.cpp
  scene/gltf_nodes.cpp
  scene/gltf_schema.cpp
  scene/gltf_validate.cpp
  scene/tangents.cpp
  scene/texture_transform.cpp
  shading/bsdf.cpp
  lookup/entry_set.cpp
  lookup/registry.cpp
  ${strategy_sources}
  lights/light.cpp
  lights/light_bvh.cpp
  lights/light_eval.cpp
  lights/light_sampler.cpp
  lights/light_set.cpp
  ${sampler_sources}
  decal/decal_set.cpp
  render/camera.cpp
  render/environment.cpp
  render/integrator.cpp
  render/renderer.cpp
  render/scene_geometry.cpp
  render/sequence.cpp
  render/session.cpp
  output/exr_assemble.cpp
  output/exr_output.cpp
  output/render_stats.cpp
  scenegen/animate.cpp
  scenegen/atrium.cpp
  scenegen/cornell.cpp
  scenegen/decal_scatter.cpp
  scenegen/decal_textures.cpp
  scenegen/mesh_builder.cpp
  scenegen/scatter.cpp)
target_include_directories(hbig_tracer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} /usr/include/stb)
target_compile_definitions(hbig_tracer PRIVATE HBIG_VERSION="${PROJECT_VERSION}")
target_link_libraries(hbig_tracer
  PUBLIC hbig::cpu hbig::gpu embree TBB::tbb TinyGLTF::TinyGLTF glm::glm nlohmann_json::nlohmann_json
  PRIVATE hbig_options ${STB_LIBRARY} simdjson::simdjson PkgConfig::WEBP draco::draco_static meshoptimizer::meshoptimizer ${CMAKE_DL_LIBS})
# Whatever links the tracer can load the plugin: built first.
add_dependencies(hbig_tracer hbig_oiio)
