# Path tracer suites: scene loading and bad input, the integrator against
# closed forms, determinism across strategies, threads and crops, normal
# maps, quilts, goldens. Their helpers (temporary folders, running hbig,
# small glTF files, rendering through the session, golden comparisons) are
# one library the decal suites share.
hbig_add_test_library(tracer_test_support SOURCES tracer_util.cpp golden_util.cpp LIBS hbig_tracer)
add_dependencies(tracer_test_support hbig)
hbig_add_suite(tracer_scene_test SOURCES scene_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_badinput_test SOURCES badinput_test.cpp LIBS tracer_test_support LABELS badinput)
hbig_add_suite(tracer_render_test SOURCES render_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_image_io_test SOURCES image_io_test.cpp LIBS tracer_test_support ${CMAKE_DL_LIBS} LABELS unit)
hbig_add_suite(tracer_golden_test SOURCES golden_test.cpp LIBS tracer_test_support LABELS golden)
hbig_add_suite(tracer_normal_map_test SOURCES normal_map_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_quilt_test SOURCES quilt_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_session_test SOURCES session_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_light_bvh_test SOURCES light_bvh_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_culling_test SOURCES culling_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_infinite_lights_test SOURCES infinite_lights_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_output_test SOURCES output_test.cpp LIBS tracer_test_support LABELS badinput)
hbig_add_suite(tracer_gltf_geometry_test SOURCES gltf_geometry_test.cpp LIBS tracer_test_support LABELS unit)
# The WebP tests encode their images with libwebp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp)
hbig_add_suite(tracer_gltf_file_test SOURCES gltf_file_test.cpp LIBS tracer_test_support PkgConfig::WEBP LABELS "unit;badinput")
# The compression tests encode their files with libdraco and libmeshoptimizer
# (Draco's static archive, as the tracer links it: tracer/CMakeLists.txt).
find_package(draco REQUIRED)
find_package(meshoptimizer REQUIRED)
hbig_add_suite(tracer_gltf_compression_test SOURCES gltf_compression_test.cpp
  LIBS tracer_test_support draco::draco_static meshoptimizer::meshoptimizer LABELS "unit;badinput")
hbig_add_suite(tracer_shipped_scenes_test SOURCES shipped_scenes_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_gltf_material_test SOURCES gltf_material_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_material_layers_test SOURCES material_layers_test.cpp LIBS tracer_test_support LABELS "unit;badinput")
hbig_add_suite(tracer_light_units_test SOURCES light_units_test.cpp LIBS tracer_test_support LABELS unit)
hbig_add_suite(tracer_animation_test SOURCES animation_test.cpp LIBS tracer_test_support LABELS "unit;badinput")
# Not a test: what alpha testing costs a render (run it by hand; README-free,
# see the file's head).
add_executable(tracer_alpha_bench alpha_bench.cpp)
target_link_libraries(tracer_alpha_bench PRIVATE hbig_tracer hbig_options)
