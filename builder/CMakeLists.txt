# The builder: CPU only, no Vulkan. One static library per stage so each stage builds and tests on its own;
# mcgim_builder is all of them. Explicit source lists.

function(mcgim_stage name)
  cmake_parse_arguments(S "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${S_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<BUILD_INTERFACE:${MCGIM_INCLUDE_DIR}>)
  target_link_libraries(${name} PUBLIC ${S_DEPS})
  target_compile_features(${name} PUBLIC cxx_std_20)
  # mcgim_core is mcgim::core here and in the installed package.
  string(REPLACE "mcgim_" "" export_name ${name})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${export_name})
  add_library(mcgim::${export_name} ALIAS ${name})
  mcgim_warnings(${name})
endfunction()

# Mesh, loaders, clean-up, topology, statistics, the grid type, RGBA pictures and their PNG files (stb), the
# parallel loops (oneTBB: one work-stealing pool for nested loops and side-by-side builds, a process-wide cap).
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
mcgim_stage(mcgim_core
  SOURCES common.cpp parallel.cpp mesh.cpp io_obj.cpp io_ply.cpp io_off.cpp io_gltf.cpp geometry_image.cpp rgba_image.cpp
  DEPS tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json Threads::Threads PkgConfig::STB
    TBB::tbb)

# The format library: MCGIM files (OpenEXR and the compact .mcz: zstd for the streams, zlib's CRC-32), §3
# reconstruction, export, the implicit texture coordinates.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
mcgim_stage(mcgim_image
  SOURCES mcgim_file.cpp mcz.cpp reconstruct.cpp export.cpp texture_mapping.cpp
  DEPS mcgim_core OpenEXR::OpenEXR PkgConfig::ZSTD PkgConfig::ZLIB)
# The §3 diagonal test and the dequantization must match the GPU bit for bit: no fused multiply-adds.
set_source_files_properties(reconstruct.cpp mcz.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

# Closest-point BVH and surface-distance metrics (PSNR).
mcgim_stage(mcgim_metrics SOURCES bvh.cpp metrics.cpp DEPS mcgim_core)

# The .mcz quantization chosen by measured PSNR.
mcgim_stage(mcgim_mcz_bits SOURCES mcz_bits.cpp DEPS mcgim_metrics mcgim_image)

# Mesh holes too small for the budget, closed before §4.1.
mcgim_stage(mcgim_close_holes SOURCES close_holes.cpp DEPS mcgim_core)
mcgim_stage(mcgim_chartify SOURCES chartify.cpp DEPS mcgim_core)
mcgim_stage(mcgim_parametrize
  SOURCES parametrize.cpp param_local_chart.cpp param_stretch.cpp param_injectivity.cpp param_start.cpp
    param_barrier.cpp param_newton.cpp
  DEPS mcgim_chartify Eigen3::Eigen)
# Per-chart rasterization (§4.4), shared by packing and sampling.
mcgim_stage(mcgim_raster SOURCES raster.cpp DEPS mcgim_parametrize mcgim_image)
mcgim_stage(mcgim_pack SOURCES pack.cpp pack_tetris.cpp pack_rectangle.cpp pack_walk.cpp pack_grow.cpp pack_layout.cpp
  DEPS mcgim_raster)
mcgim_stage(mcgim_sample SOURCES sample.cpp zipper.cpp DEPS mcgim_raster mcgim_pack mcgim_image)
mcgim_stage(mcgim_optimize SOURCES optimize.cpp DEPS mcgim_metrics mcgim_image)
mcgim_stage(mcgim_build SOURCES build.cpp remedies.cpp levels.cpp chart_count.cpp
  DEPS mcgim_optimize mcgim_sample mcgim_close_holes)
# Scenes: instances of MCGIMs and meshes with transforms and a camera, read from JSON scene files.
mcgim_stage(mcgim_scene SOURCES scene.cpp DEPS mcgim_build nlohmann_json::nlohmann_json)
# The figures of every stage as JSON (the keys of --json and of the Python module's dicts).
mcgim_stage(mcgim_report SOURCES json_report.cpp DEPS mcgim_build nlohmann_json::nlohmann_json)
# Texture transfer onto the implicit MCGIM parametrization (Figure 10).
mcgim_stage(mcgim_texture SOURCES texture.cpp DEPS mcgim_metrics mcgim_image)

add_library(mcgim_builder INTERFACE)
set_target_properties(mcgim_builder PROPERTIES EXPORT_NAME builder)
add_library(mcgim::builder ALIAS mcgim_builder)
target_link_libraries(mcgim_builder INTERFACE mcgim_report mcgim_scene mcgim_build mcgim_mcz_bits mcgim_texture mcgim_optimize
  mcgim_sample mcgim_pack mcgim_raster mcgim_parametrize mcgim_chartify mcgim_close_holes mcgim_metrics mcgim_image mcgim_core)
