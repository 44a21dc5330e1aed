# A tool started through tools/launch: bin/NAME (the launcher) sets glibc's malloc tunables and
# runs libexec/exshade/NAME (the target NAME, which builds its launcher too).
function(exshade_launched_tool name)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/libexec/exshade)
  add_executable(${name}-launcher ${PROJECT_SOURCE_DIR}/tools/launch/launch.cpp)
  target_compile_definitions(${name}-launcher PRIVATE EXSHADE_TOOL="${name}")
  target_link_options(${name}-launcher PRIVATE -Wl,--as-needed)
  set_target_properties(${name}-launcher PROPERTIES OUTPUT_NAME ${name} RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  add_dependencies(${name} ${name}-launcher)
endfunction()

add_subdirectory(exshade-prep)
add_subdirectory(exshade-render)
add_subdirectory(exshade-inspect)
add_subdirectory(exshade-view)
