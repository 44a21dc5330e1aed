add_executable(exshade-prep main.cpp)
target_link_libraries(exshade-prep PRIVATE exshade_stack)
set_target_properties(exshade-prep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
