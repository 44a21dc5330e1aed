add_library(exshade_grids STATIC scenes.cpp)
target_include_directories(exshade_grids PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(exshade_grids PUBLIC exshade_io)

# exshade_scenes_tool: the tool's option table, parser and run (scenes_tool.h), which its main() and
# tests/options/ link
add_library(exshade_scenes_tool STATIC scenes_tool.cpp)
target_link_libraries(exshade_scenes_tool PUBLIC exshade_grids)
add_executable(exshade-scenes make_scenes.cpp)
target_link_libraries(exshade-scenes PRIVATE exshade_scenes_tool)
