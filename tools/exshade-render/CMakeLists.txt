add_executable(exshade-render main.cpp)
target_link_libraries(exshade-render PRIVATE exshade_render)
exshade_launched_tool(exshade-render) # bin/exshade-render is its launcher (tools/launch)
