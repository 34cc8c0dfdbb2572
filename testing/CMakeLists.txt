# What tests, benchmarks and `mcgim bench` share, outside the product libraries: synthetic MCGIMs and
# procedural meshes (fixtures), and the engine's frame-time harness.
add_library(mcgim_fixtures STATIC synthetic.cpp procedural.cpp)
target_include_directories(mcgim_fixtures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mcgim_fixtures PUBLIC mcgim_image mcgim_core)
set_target_properties(mcgim_fixtures PROPERTIES POSITION_INDEPENDENT_CODE ON)
mcgim_warnings(mcgim_fixtures)

add_library(mcgim_engine_bench STATIC engine_bench.cpp)
target_link_libraries(mcgim_engine_bench PUBLIC mcgim_engine mcgim_fixtures)
mcgim_warnings(mcgim_engine_bench)

# Frozen chartify/parametrize/pack outputs read by tests of the later stages (tests/data/*.frozen).
add_library(mcgim_frozen_stages STATIC frozen_stages.cpp)
target_include_directories(mcgim_frozen_stages PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mcgim_frozen_stages PUBLIC mcgim_pack mcgim_image)
mcgim_warnings(mcgim_frozen_stages)
