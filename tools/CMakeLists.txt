add_subdirectory(exshade-prep)
add_subdirectory(exshade-render)
