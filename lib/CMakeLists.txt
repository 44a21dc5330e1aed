# One static library per pipeline step; dependencies point one way:
# common <- io <- classify <- gradient <- stack <- shading <- render, and io <- image <- render
function(exshade_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(exshade_${name} STATIC ${A_SOURCES})
  target_include_directories(exshade_${name} PUBLIC ${PROJECT_SOURCE_DIR}/lib ${PROJECT_SOURCE_DIR})
  target_link_libraries(exshade_${name} PUBLIC ${A_DEPS})
  target_compile_definitions(exshade_${name} PUBLIC EXSHADE_VERSION="${PROJECT_VERSION}")
endfunction()

exshade_library(common SOURCES common/atomic_file.cpp common/cli.cpp common/parse.cpp common/progress.cpp common/tool.cpp
                DEPS Threads::Threads TBB::tbb CLI11::CLI11)
exshade_library(io SOURCES io/volume.cpp io/formats.cpp io/slices.cpp io/frame.cpp io/vdb_file.cpp io/vdb_write.cpp
                DEPS exshade_common OpenVDB::openvdb TBB::tbb exshade_nifti exshade_teem)
exshade_library(classify SOURCES classify/classify.cpp DEPS exshade_io)
exshade_library(gradient SOURCES gradient/gradient.cpp DEPS exshade_io)
exshade_library(stack SOURCES stack/smooth.cpp stack/cascade.cpp stack/coarsen.cpp stack/stack_file.cpp stack/parts.cpp stack/partition.cpp stack/prepare.cpp stack/inspect.cpp stack/load.cpp
                DEPS exshade_classify exshade_gradient)
exshade_library(shading SOURCES shading/shading.cpp DEPS exshade_common glm::glm)
exshade_library(image SOURCES image/image_io.cpp image/look.cpp image/frame_attributes.cpp image/difference.cpp
                DEPS exshade_io OpenEXR::OpenEXR PNG::PNG)
# the exaggerated marchers, a pair of level counts a generated translation unit
set(EXSHADE_EXAGGERATED_MARCHERS)
foreach(pair "1;2" "3;4" "5;6" "7;8")
  list(GET pair 0 EXSHADE_LEVELS_A)
  list(GET pair 1 EXSHADE_LEVELS_B)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/render/integrate/march_exaggerated_${EXSHADE_LEVELS_A}${EXSHADE_LEVELS_B}.cpp)
  configure_file(render/integrate/march_exaggerated.cpp.in ${out} @ONLY)
  list(APPEND EXSHADE_EXAGGERATED_MARCHERS ${out})
endforeach()
# render/: scene/ (built once per scene), march/ (a ray's lattice and walks), shade/ (one shader a
# model), integrate/ (the compositing loop; each model's marchers in their own translation unit)
exshade_library(render SOURCES render/camera.cpp render/renderer.cpp render/pick.cpp
                               render/scene/transfer_function.cpp render/scene/occupancy.cpp render/scene/density_bricks.cpp
                               render/scene/leaf_map.cpp render/scene/normal_pack.cpp render/scene/scene.cpp
                               render/integrate/march_none.cpp render/integrate/march_one_level.cpp ${EXSHADE_EXAGGERATED_MARCHERS}
                DEPS exshade_shading exshade_stack exshade_image nlohmann_json::nlohmann_json)
# F16C (EXSHADE_F16C) only where half floats are widened or narrowed in a hot loop: the marchers
# that read the normal pack, the pack's build, the EXR writer. Not everywhere: -mf16c implies
# AVX, and AVX's code for the unshaded marcher took 1.10x SSE2's time (tests/bench/ab_frame.sh)
if(EXSHADE_F16C)
  set_source_files_properties(render/integrate/march_one_level.cpp ${EXSHADE_EXAGGERATED_MARCHERS}
                              render/scene/normal_pack.cpp image/image_io.cpp PROPERTIES COMPILE_OPTIONS -mf16c)
endif()
# MPI: the world a tool runs in, the distributed prep and render (MPI initialised only under mpirun)
exshade_library(distributed SOURCES distributed/world.cpp distributed/prep.cpp distributed/composite.cpp distributed/render.cpp
                DEPS exshade_render exshade_stack MPI::MPI_CXX)
