# libFuzzer harnesses (EXSHADE_FUZZ=ON, clang): one per reader or parser, each an executable in
# build-fuzz/fuzz/. Seed corpora live in fuzz/corpus/<harness>/. See fuzz/README.md.
function(exshade_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/fuzz)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

exshade_fuzzer(fuzz_vdb exshade_stack)
exshade_fuzzer(fuzz_nifti exshade_io)
exshade_fuzzer(fuzz_nifti_gz exshade_io ZLIB::ZLIB)
exshade_fuzzer(fuzz_nrrd exshade_io)
exshade_fuzzer(fuzz_nrrd_detached exshade_io)
exshade_fuzzer(fuzz_raw exshade_io)
exshade_fuzzer(fuzz_tf_json exshade_render)
exshade_fuzzer(fuzz_colormap_json exshade_render)
exshade_fuzzer(fuzz_options_prep exshade_prep_tool)
exshade_fuzzer(fuzz_options_render exshade_render_tool)
exshade_fuzzer(fuzz_options_inspect exshade_inspect_tool)
exshade_fuzzer(fuzz_view_request exshade_view_request)

# A tool that writes the seed corpora from exshade's own writers (scripts/fuzz.sh --seeds).
add_executable(make_fuzz_seeds make_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE exshade_stack exshade_grids)
