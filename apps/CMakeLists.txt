add_subdirectory(mcgim)
add_subdirectory(viewer)
add_subdirectory(texture_demo)
