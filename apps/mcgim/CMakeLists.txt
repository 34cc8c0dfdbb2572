find_package(CLI11 REQUIRED CONFIG)
# The debug files of `mcgim chartify` and `mcgim pack` (charts as PLY, atlas as OBJ, layout as PNG); its tests link it.
add_library(mcgim_debug_files STATIC debug_files.cpp)
target_include_directories(mcgim_debug_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mcgim_debug_files PUBLIC mcgim_pack)
mcgim_warnings(mcgim_debug_files)
add_executable(mcgim main.cpp cli.cpp cmd_info.cpp cmd_compare.cpp cmd_export.cpp cmd_build.cpp cmd_demo.cpp
  cmd_chartify.cpp cmd_pack.cpp cmd_render.cpp cmd_table1.cpp cmd_bench.cpp cmd_view.cpp cmd_texture.cpp cmd_encode.cpp cmd_bench_compress.cpp
  cmd_bench_lod.cpp cmd_bench_scene.cpp cmd_bench_charts.cpp build_one.cpp cmd_batch.cpp batch_plan.cpp)
target_include_directories(mcgim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# meshoptimizer (Debian libmeshoptimizer-dev): the simplifier `mcgim bench lod` measures every level against.
find_package(meshoptimizer REQUIRED CONFIG)
target_link_libraries(mcgim PRIVATE mcgim_builder mcgim_debug_files mcgim_scene_input mcgim_engine mcgim_engine_bench mcgim_viewer CLI11::CLI11 meshoptimizer::meshoptimizer)
mcgim_warnings(mcgim)

# The Draco decoder `mcgim bench compress` times (Debian libdraco-dev), beside the mcgim executable: libdraco
# exports its own tinygltf, which must stay out of the process that loads glTF files.
find_package(draco REQUIRED CONFIG)
add_executable(mcgim-draco-decode draco_decode_timer.cpp)
target_link_libraries(mcgim-draco-decode PRIVATE draco::draco)
add_dependencies(mcgim mcgim-draco-decode)
