# GLSL compiled to SPIR-V at build time by glslangValidator (#include dependencies tracked through its depfile)
# and embedded in the engine as uint32_t arrays: <build>/shaders/spv/<name>_<stage>.spv.h defines
# k<Name><Stage>Spv. shared.h holds the structs and constants C++ and GLSL both include.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

set(MCGIM_SHADERS expand.comp compact_count.comp compact_scan.comp compact_scatter.comp mesh.vert mesh.frag)
set(spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spv)
file(MAKE_DIRECTORY ${spv_dir})

set(spv_headers)
foreach(shader ${MCGIM_SHADERS})
  string(REPLACE "." "_" stem ${shader})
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
  set(out ${spv_dir}/${stem}.spv.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${GLSLANG_VALIDATOR} --target-env vulkan1.2 -I${CMAKE_CURRENT_SOURCE_DIR} --vn ${var}
            --depfile ${out}.d -o ${out} ${CMAKE_CURRENT_SOURCE_DIR}/${shader}
    MAIN_DEPENDENCY ${CMAKE_CURRENT_SOURCE_DIR}/${shader}
    DEPFILE ${out}.d
    COMMENT "glslangValidator ${shader}"
    VERBATIM)
  list(APPEND spv_headers ${out})
endforeach()

add_custom_target(mcgim_shaders_spv DEPENDS ${spv_headers})
add_library(mcgim_shaders INTERFACE)
target_include_directories(mcgim_shaders INTERFACE ${CMAKE_CURRENT_SOURCE_DIR} ${spv_dir})
add_dependencies(mcgim_shaders mcgim_shaders_spv)
