# The Vulkan engine: device set-up, resources, the §3 compute expansion, headless rendering, PNG out.
find_package(Vulkan REQUIRED)
find_package(PkgConfig REQUIRED)

add_library(mcgim_engine STATIC device.cpp resources.cpp expand.cpp lod.cpp pipeline.cpp renderer.cpp gpu_texture.cpp
  png.cpp cull.cpp gpu_scene.cpp)
target_include_directories(mcgim_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${MCGIM_INCLUDE_DIR}>)
target_link_libraries(mcgim_engine PUBLIC mcgim_image mcgim_core mcgim_shaders Vulkan::Vulkan)
set_target_properties(mcgim_engine PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME engine)
add_library(mcgim::engine ALIAS mcgim_engine)
mcgim_warnings(mcgim_engine)
# cullItem must match cull.glsl's float test: no fused multiply-adds.
set_source_files_properties(cull.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
