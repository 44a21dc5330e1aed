# exshade_prep_tool: the tool's option table, parser and run (prep_tool.h), which its main(),
# tests/options/ and the option fuzzer link
add_library(exshade_prep_tool STATIC prep_tool.cpp)
target_link_libraries(exshade_prep_tool PUBLIC exshade_stack exshade_distributed)
add_executable(exshade-prep main.cpp)
target_link_libraries(exshade-prep PRIVATE exshade_prep_tool)
exshade_launched_tool(exshade-prep) # bin/exshade-prep is its launcher (tools/launch)
