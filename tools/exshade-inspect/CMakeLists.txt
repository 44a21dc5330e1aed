# exshade_inspect_tool: the tool's option table, parser and run (inspect_tool.h), which its main(),
# tests/options/ and the option fuzzer link
add_library(exshade_inspect_tool STATIC inspect_tool.cpp)
target_link_libraries(exshade_inspect_tool PUBLIC exshade_stack exshade_image PRIVATE nlohmann_json::nlohmann_json)
add_executable(exshade-inspect main.cpp)
target_link_libraries(exshade-inspect PRIVATE exshade_inspect_tool)
set_target_properties(exshade-inspect PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
