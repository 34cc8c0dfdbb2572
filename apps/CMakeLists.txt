# What the command line and the viewer share: scenes as the apps take them (a scene file or --grid).
add_library(mcgim_scene_input STATIC common/scene_input.cpp)
target_include_directories(mcgim_scene_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(mcgim_scene_input PUBLIC mcgim_scene mcgim_engine)
mcgim_warnings(mcgim_scene_input)

add_subdirectory(mcgim)
add_subdirectory(viewer)
add_subdirectory(texture_demo)
