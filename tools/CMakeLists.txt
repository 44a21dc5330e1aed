add_subdirectory(exshade-prep)
