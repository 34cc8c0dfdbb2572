add_subdirectory(mcgim)
add_subdirectory(viewer)
