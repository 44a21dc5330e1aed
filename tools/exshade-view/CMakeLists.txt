# exshade_view_tool: the viewer's request parser, render service, HTTP server and option table
# (view_tool.h), which its main(), the tests and the request fuzzer link. The page (page/) is
# built into it (page_files.cpp, generated).
set(page_files index.html viewer.js viewer.css)
set(page_sources ${page_files})
list(TRANSFORM page_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/page/)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/page
          "-DFILES=${page_files}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${page_sources} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the viewer's page" VERBATIM)

add_library(exshade_view_request STATIC request.cpp)
target_link_libraries(exshade_view_request PUBLIC exshade_render_tool)
add_library(exshade_view_tool STATIC view_tool.cpp render_service.cpp http_server.cpp ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp)
target_include_directories(exshade_view_tool PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(exshade_view_tool PUBLIC exshade_view_request PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
add_executable(exshade-view main.cpp)
target_link_libraries(exshade-view PRIVATE exshade_view_tool)
exshade_launched_tool(exshade-view) # bin/exshade-view is its launcher (tools/launch)
