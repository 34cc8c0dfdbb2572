add_subdirectory(mcgim)
