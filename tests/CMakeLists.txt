find_package(GTest REQUIRED)
include(GoogleTest)

add_library(exshade_testing STATIC support/testing.cpp support/options.cpp)
target_include_directories(exshade_testing PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(exshade_testing PUBLIC exshade_grids exshade_stack GTest::gtest)
target_compile_definitions(exshade_testing PUBLIC
  EXSHADE_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
  EXSHADE_SCENES="$<TARGET_FILE:exshade-scenes>")

function(exshade_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE exshade_testing GTest::gtest_main ${ARGN})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

exshade_test(test_io)
exshade_test(test_frame exshade_render)
exshade_test(test_gradient)
exshade_test(test_stack)
exshade_test(test_compact exshade_render)
exshade_test(test_cascade)
exshade_test(test_parts)
exshade_test(test_distributed exshade_render_tool)
add_dependencies(test_distributed exshade-prep exshade-render exshade-scenes)
exshade_test(test_prep_cli)
add_dependencies(test_prep_cli exshade-prep exshade-scenes)
exshade_test(test_render exshade_render OpenImageIO::OpenImageIO)
target_sources(test_render PRIVATE test_shading.cpp) # two translation units, compiled in parallel
exshade_test(test_marcher exshade_render)
target_sources(test_marcher PRIVATE test_scene_build.cpp)
if(EXSHADE_F16C) # the NormalPack tests check F16C's widening against the portable one; the
  # exaggerated shader's tests and the NanoVDB benchmark run it as the renderer does
  set_source_files_properties(test_scene_build.cpp test_shading.cpp bench/bench_nanovdb.cpp PROPERTIES COMPILE_OPTIONS -mf16c)
endif()
exshade_test(test_render_cli exshade_render)
add_dependencies(test_render_cli exshade-prep exshade-render exshade-scenes)
exshade_test(test_inspect_cli exshade_render nlohmann_json::nlohmann_json OpenImageIO::OpenImageIO)
add_dependencies(test_inspect_cli exshade-prep exshade-inspect exshade-scenes)
# Each tool's option table (its library, exshade_<tool>_tool): --help and the parser agree.
add_executable(test_options options/prep.cpp options/render.cpp options/inspect.cpp options/scenes.cpp)
target_link_libraries(test_options PRIVATE exshade_testing exshade_prep_tool exshade_render_tool exshade_inspect_tool
                                           exshade_scenes_tool GTest::gtest_main)
gtest_discover_tests(test_options DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
add_dependencies(test_options exshade-prep exshade-render exshade-inspect exshade-scenes)
exshade_test(test_vdb_check)
add_dependencies(test_vdb_check exshade-prep exshade-render exshade-inspect)
exshade_test(test_launch)
add_dependencies(test_launch exshade-prep exshade-render)
exshade_test(test_view exshade_view_tool)
# The viewer end to end, on Colin27 (prepped once, a fixture): a load-and-fault test of the server
# and the page in headless Chromium (tests/view/; Debian's chromium, chromium-driver, python3-selenium)
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/view-test)
add_test(NAME View.PrepColin27 COMMAND ${PROJECT_BINARY_DIR}/bin/exshade-prep
         /usr/share/mricron/templates/ch2bet.nii.gz -o ${PROJECT_BINARY_DIR}/view-test/ch2bet.vdb --quiet)
set_tests_properties(View.PrepColin27 PROPERTIES FIXTURES_SETUP colin27 TIMEOUT 600)
add_test(NAME View.ServerSurvivesLoadAndFaults COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/view/load_test.py
         ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/view-test/ch2bet.vdb)
add_test(NAME View.BrowserShowsTheRenderersPixels COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/view/browser_test.py
         ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/view-test/ch2bet.vdb)
set_tests_properties(View.ServerSurvivesLoadAndFaults View.BrowserShowsTheRenderersPixels PROPERTIES
                     FIXTURES_REQUIRED colin27 TIMEOUT 900 RUN_SERIAL TRUE)
add_dependencies(test_view exshade-view exshade-prep exshade-render)

# Benchmarks: their own targets, run by scripts/bench.sh, never by ctest, and not built under the
# sanitizers (nothing runs them there; they would only lengthen CI's sanitizer build).
exshade_test(test_accuracy)
if(NOT EXSHADE_SANITIZE)
add_executable(bench_accuracy bench/bench_accuracy.cpp)
target_link_libraries(bench_accuracy PRIVATE exshade_grids exshade_render OpenImageIO::OpenImageIO)
add_executable(bench_write bench/bench_write.cpp)
target_link_libraries(bench_write PRIVATE exshade_render_tool)
add_executable(bench_coarse bench/bench_coarse.cpp)
target_link_libraries(bench_coarse PRIVATE exshade_render)
add_executable(bench_skipping bench/bench_skipping.cpp)
target_link_libraries(bench_skipping PRIVATE exshade_render)
add_executable(bench_nanovdb bench/bench_nanovdb.cpp)
target_link_libraries(bench_nanovdb PRIVATE exshade_render)
add_executable(bench_compact bench/bench_compact.cpp)
target_link_libraries(bench_compact PRIVATE exshade_grids exshade_render)
add_executable(bench_bricks bench/bench_bricks.cpp)
target_link_libraries(bench_bricks PRIVATE exshade_render)
add_executable(upsample bench/upsample.cpp)
target_link_libraries(upsample PRIVATE exshade_io)
add_executable(bench_frame bench/bench_frame.cpp)
target_link_libraries(bench_frame PRIVATE exshade_render)
add_executable(bench_look bench/bench_look.cpp)
target_link_libraries(bench_look PRIVATE exshade_render)
add_executable(opacity_grid bench/opacity_grid.cpp)
target_link_libraries(opacity_grid PRIVATE exshade_render)
add_executable(bench_gradient bench/bench_gradient.cpp)
target_link_libraries(bench_gradient PRIVATE exshade_classify exshade_gradient)
endif()

# every document the sources and docs name is in the repository
add_test(NAME Docs.EveryNamedDocumentIsInTheRepository COMMAND bash ${PROJECT_SOURCE_DIR}/tests/check_docs.sh)

# Every fuzz harness (fuzz/) built with a plain main that replays its seed corpus and every past
# finding (fuzz/regressions/<harness>/): the regression tests for what the fuzzers found.
set(EXSHADE_FUZZ_HARNESSES
  "fuzz_vdb:exshade_stack" "fuzz_nifti:exshade_io" "fuzz_nifti_gz:exshade_io" "fuzz_nrrd:exshade_io"
  "fuzz_nrrd_detached:exshade_io" "fuzz_raw:exshade_io" "fuzz_tf_json:exshade_render"
  "fuzz_colormap_json:exshade_render" "fuzz_options_prep:exshade_prep_tool"
  "fuzz_options_render:exshade_render_tool" "fuzz_options_inspect:exshade_inspect_tool"
  "fuzz_view_request:exshade_view_request")
foreach(entry ${EXSHADE_FUZZ_HARNESSES})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 h)
  list(GET parts 1 lib)
  add_executable(replay_${h} ${PROJECT_SOURCE_DIR}/fuzz/${h}.cpp ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
  target_include_directories(replay_${h} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/fuzz)
  target_link_libraries(replay_${h} PRIVATE ${lib} ZLIB::ZLIB nlohmann_json::nlohmann_json)
  set(inputs ${PROJECT_SOURCE_DIR}/fuzz/corpus/${h})
  if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/regressions/${h})
    list(APPEND inputs ${PROJECT_SOURCE_DIR}/fuzz/regressions/${h})
  endif()
  add_test(NAME FuzzReplay.${h} COMMAND replay_${h} ${inputs})
  set_tests_properties(FuzzReplay.${h} PROPERTIES TIMEOUT 600)
endforeach()
# The seed-corpus writer (also built in the fuzz build; scripts/fuzz.sh --seeds runs that one).
add_executable(make_fuzz_seeds ${PROJECT_SOURCE_DIR}/fuzz/make_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE exshade_stack exshade_grids)
