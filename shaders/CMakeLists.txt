# GLSL compiled to SPIR-V at build time by glslangValidator (#include dependencies tracked through its depfile)
# and embedded as uint32_t arrays: <spv dir>/<name>_<stage>.spv.h defines k<Name><Stage>Spv.
# shared.h holds the structs and constants C++ and GLSL both include.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# mcgim_spirv_headers(<target> SPV_DIR <dir> SOURCES <files...> [INCLUDES <dirs...>]): a custom target that
# compiles each file (relative to the current source dir, or absolute) into <dir>; shaders/ is always on the
# include path. Usable from other folders (the viewer) for their own shaders.
function(mcgim_spirv_headers target)
  cmake_parse_arguments(S "" "SPV_DIR" "SOURCES;INCLUDES" ${ARGN})
  file(MAKE_DIRECTORY ${S_SPV_DIR})
  set(includes -I${MCGIM_SHADERS_DIR})
  foreach(dir ${S_INCLUDES})
    list(APPEND includes -I${dir})
  endforeach()
  set(headers)
  foreach(shader ${S_SOURCES})
    get_filename_component(src ${shader} ABSOLUTE)
    get_filename_component(name ${shader} NAME)
    string(REPLACE "." "_" stem ${name})
    # expand.comp -> kExpandCompSpv
    string(REPLACE "_" ";" parts ${stem})
    set(var "k")
    foreach(part ${parts})
      string(SUBSTRING ${part} 0 1 first)
      string(TOUPPER ${first} first)
      string(SUBSTRING ${part} 1 -1 rest)
      string(APPEND var ${first}${rest})
    endforeach()
    string(APPEND var "Spv")
    set(out ${S_SPV_DIR}/${stem}.spv.h)
    add_custom_command(
      OUTPUT ${out}
      COMMAND ${GLSLANG_VALIDATOR} --target-env vulkan1.2 ${includes} --vn ${var} --depfile ${out}.d -o ${out} ${src}
      MAIN_DEPENDENCY ${src}
      DEPFILE ${out}.d
      COMMENT "glslangValidator ${name}"
      VERBATIM)
    list(APPEND headers ${out})
  endforeach()
  add_custom_target(${target} DEPENDS ${headers})
endfunction()

set(MCGIM_SHADERS_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "shaders/ (shared.h)")
set(spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spv)
mcgim_spirv_headers(mcgim_shaders_spv SPV_DIR ${spv_dir}
  SOURCES expand.comp expand_q16.comp compact_count.comp compact_scan.comp compact_scatter.comp mesh.vert mesh.frag
  mesh_texture.vert mesh_texture_uv.vert mesh_texture.frag tile_bounds.comp tile_scan.comp tile_scatter.comp
  cull_count.comp cull_scan.comp cull_scatter.comp depth_pyramid.comp depth_pyramid_ms.comp
  scene.vert)

add_library(mcgim_shaders INTERFACE)
# shared.h; the SPIR-V headers only in the build tree (the engine's .cpp files include them).
target_include_directories(mcgim_shaders INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${spv_dir}>)
set_target_properties(mcgim_shaders PROPERTIES EXPORT_NAME shaders)
add_dependencies(mcgim_shaders mcgim_shaders_spv)
