# The interactive viewer (`mcgim view`, issue 9): GLFW window, Vulkan swapchain, Dear ImGui 1.86 overlay.
# GLFW and ImGui stay here (STYLE.md); the engine provides the device, the §3 expansion and the draw.
find_package(glfw3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)  # Debian libimgui-dev: GLFW + Vulkan backends included
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# The viewer's own shaders (chart-id picking attachment, selected-chart highlight), embedded like the engine's:
# <build>/apps/viewer/spv/<name>_<stage>.spv.h defines k<Name><Stage>Spv.
set(viewer_shaders viewer_pick.vert viewer_pick.frag viewer_highlight.frag viewer_picture.vert viewer_picture.frag)
set(viewer_spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spv)
file(MAKE_DIRECTORY ${viewer_spv_dir})
set(viewer_spv_headers)
foreach(shader ${viewer_shaders})
  string(REPLACE "." "_" stem ${shader})
  string(REPLACE "_" ";" parts ${stem})
  set(var "k")
  foreach(part ${parts})
    string(SUBSTRING ${part} 0 1 first)
    string(TOUPPER ${first} first)
    string(SUBSTRING ${part} 1 -1 rest)
    string(APPEND var ${first}${rest})
  endforeach()
  string(APPEND var "Spv")
  set(out ${viewer_spv_dir}/${stem}.spv.h)
  set(src ${PROJECT_SOURCE_DIR}/shaders/${shader})
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${GLSLANG_VALIDATOR} --target-env vulkan1.2 -I${PROJECT_SOURCE_DIR}/shaders -I${CMAKE_CURRENT_SOURCE_DIR}
            --vn ${var} -o ${out} ${src}
    MAIN_DEPENDENCY ${src}
    DEPENDS ${PROJECT_SOURCE_DIR}/shaders/shared.h ${CMAKE_CURRENT_SOURCE_DIR}/viewer_shared.h
    COMMENT "glslangValidator ${shader}"
    VERBATIM)
  list(APPEND viewer_spv_headers ${out})
endforeach()
add_custom_target(mcgim_viewer_spv DEPENDS ${viewer_spv_headers})

add_library(mcgim_viewer STATIC viewer.cpp viewer_cli.cpp viewer_model.cpp viewer_passes.cpp swapchain.cpp)
add_dependencies(mcgim_viewer mcgim_viewer_spv)
target_include_directories(mcgim_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${viewer_spv_dir})
target_link_libraries(mcgim_viewer PUBLIC mcgim_builder mcgim_engine CLI11::CLI11 PRIVATE PkgConfig::IMGUI glfw)
mcgim_warnings(mcgim_viewer)
