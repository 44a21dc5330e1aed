add_subdirectory(exshade-prep)
add_subdirectory(exshade-render)
add_subdirectory(exshade-inspect)
