find_package(CLI11 REQUIRED CONFIG)
add_executable(mcgim main.cpp)
target_link_libraries(mcgim PRIVATE mcgim_core CLI11::CLI11)
mcgim_warnings(mcgim)
