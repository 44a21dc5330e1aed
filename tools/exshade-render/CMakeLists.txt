# exshade_render_tool: the tool's option table, parser and run (render_tool.h), which its main(),
# tests/options/ and the option fuzzer link
add_library(exshade_render_tool STATIC render_tool.cpp render_ranks.cpp)
target_link_libraries(exshade_render_tool PUBLIC exshade_render exshade_distributed)
add_executable(exshade-render main.cpp)
target_link_libraries(exshade-render PRIVATE exshade_render_tool)
exshade_launched_tool(exshade-render) # bin/exshade-render is its launcher (tools/launch)
