add_library(exshade_grids STATIC scenes.cpp)
target_include_directories(exshade_grids PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(exshade_grids PUBLIC exshade_io)

add_executable(exshade-scenes make_scenes.cpp)
target_link_libraries(exshade-scenes PRIVATE exshade_grids exshade_stack)
