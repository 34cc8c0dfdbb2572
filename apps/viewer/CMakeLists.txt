# The interactive viewer (`mcgim view`): GLFW window, Vulkan swapchain, Dear ImGui 1.86 overlay.
# GLFW and ImGui stay here (the libraries know no window system); the engine provides the device, the §3
# expansion and the draw.
find_package(glfw3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)  # Debian libimgui-dev: GLFW + Vulkan backends included

# The viewer's own shaders (chart-id picking attachment, selected-chart highlight, the 2D view), compiled and
# embedded by the engine's mcgim_spirv_headers (shaders/CMakeLists.txt): <spv>/<name>_<stage>.spv.h.
set(viewer_spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spv)
set(viewer_shaders)
foreach(shader viewer_pick.vert viewer_pick.frag viewer_highlight.frag viewer_picture.vert viewer_picture.frag)
  list(APPEND viewer_shaders ${PROJECT_SOURCE_DIR}/shaders/${shader})
endforeach()
mcgim_spirv_headers(mcgim_viewer_spv SPV_DIR ${viewer_spv_dir} SOURCES ${viewer_shaders}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR})

add_library(mcgim_viewer STATIC viewer.cpp viewer_cli.cpp viewer_model.cpp viewer_passes.cpp viewer_scene.cpp
  swapchain.cpp)
add_dependencies(mcgim_viewer mcgim_viewer_spv)
target_include_directories(mcgim_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${viewer_spv_dir})
target_link_libraries(mcgim_viewer PUBLIC mcgim_builder mcgim_scene_input mcgim_engine CLI11::CLI11 PRIVATE PkgConfig::IMGUI glfw)
mcgim_warnings(mcgim_viewer)
