# libFuzzer targets (README "Fuzzing"): built only by the fuzz preset (clang,
# AddressSanitizer + UBSan, every library instrumented for coverage by
# -fsanitize=fuzzer-no-link from the top level). tools/fuzz.sh builds and
# runs them over a seed corpus; a finding exits non-zero.
function(hbig_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE hbig_tracer hbig_options)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

hbig_fuzzer(fuzz_gltf gltf_fuzzer.cpp)
target_compile_definitions(fuzz_gltf PRIVATE HBIG_FUZZ_EXTENSION=".gltf")
hbig_fuzzer(fuzz_glb gltf_fuzzer.cpp)
target_compile_definitions(fuzz_glb PRIVATE HBIG_FUZZ_EXTENSION=".glb")
hbig_fuzzer(fuzz_query_text query_text_fuzzer.cpp ${PROJECT_SOURCE_DIR}/tools/hbig/text_input.cpp)
target_include_directories(fuzz_query_text PRIVATE ${PROJECT_SOURCE_DIR}/tools/hbig)
hbig_fuzzer(fuzz_hbig_build hbig_build_fuzzer.cpp)
