add_executable(exshade-prep main.cpp)
target_link_libraries(exshade-prep PRIVATE exshade_stack)
exshade_launched_tool(exshade-prep) # bin/exshade-prep is its launcher (tools/launch)
