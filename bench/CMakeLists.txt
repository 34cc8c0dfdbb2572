# Google Benchmark targets, one per stage: bench/bench_<name>.cpp. `./run.sh bench` runs them.
find_package(benchmark REQUIRED)
function(mcgim_bench name)
  add_executable(bench_${name} bench_${name}.cpp)
  target_link_libraries(bench_${name} PRIVATE ${ARGN} benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(bench_${name} PRIVATE MCGIM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets"
    MCGIM_SHARED_MESHES_DIR="${PROJECT_SOURCE_DIR}/../shared/meshes")
  mcgim_warnings(bench_${name})
endfunction()
mcgim_bench(metrics mcgim_metrics)
mcgim_bench(image mcgim_image)
mcgim_bench(engine mcgim_engine)
mcgim_bench(io mcgim_core)
mcgim_bench(chartify mcgim_chartify)
