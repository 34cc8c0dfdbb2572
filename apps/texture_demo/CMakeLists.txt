# texture-demo (Figure 10): spot's MCGIM texture-mapped with implicit coordinates, rendered headless.
find_package(CLI11 REQUIRED CONFIG)
add_executable(texture_demo main.cpp)
set_target_properties(texture_demo PROPERTIES OUTPUT_NAME texture-demo)
target_link_libraries(texture_demo PRIVATE mcgim_builder mcgim_engine CLI11::CLI11)
target_compile_definitions(texture_demo PRIVATE MCGIM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
mcgim_warnings(texture_demo)
