# Another project using mcgim: the library example built against an installed mcgim (find_package, with
# CMAKE_PREFIX_PATH at the prefix) or, with -DMCGIM_SOURCE_DIR=<mcgim checkout>, through add_subdirectory.
cmake_minimum_required(VERSION 3.25)
project(mcgim_consumer LANGUAGES CXX)
if(MCGIM_SOURCE_DIR)
  add_subdirectory(${MCGIM_SOURCE_DIR} mcgim)
else()
  find_package(mcgim 0.1 CONFIG REQUIRED)
endif()
add_executable(consumer ../library_example.cpp)
target_link_libraries(consumer PRIVATE mcgim::builder mcgim::engine)
