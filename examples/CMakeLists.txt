# The README's library example, built with the apps and run by the tests (validation layers on, any message
# fails it).
add_executable(library_example library_example.cpp)
target_link_libraries(library_example PRIVATE mcgim_builder mcgim_engine)
mcgim_warnings(library_example)
if(MCGIM_BUILD_TESTS)
  add_test(NAME Example.LibraryExampleBuildsWritesAndRendersAMesh
           COMMAND library_example ${PROJECT_SOURCE_DIR}/assets/teapot.obj ${CMAKE_CURRENT_BINARY_DIR}/teapot.exr
                   ${CMAKE_CURRENT_BINARY_DIR}/teapot.png)
  set_tests_properties(Example.LibraryExampleBuildsWritesAndRendersAMesh PROPERTIES
    ENVIRONMENT "VK_INSTANCE_LAYERS=VK_LAYER_KHRONOS_validation"
    PASS_REGULAR_EXPRESSION "packing [0-9.]+%"
    FAIL_REGULAR_EXPRESSION "Validation|VUID|error"
    TIMEOUT 300)
endif()
if(MCGIM_BUILD_TESTS)
  add_test(NAME Example.ReadmeQuotesTheLibraryExample
           COMMAND ${CMAKE_COMMAND} -DEXAMPLE=${CMAKE_CURRENT_SOURCE_DIR}/library_example.cpp
                   -DREADME=${PROJECT_SOURCE_DIR}/README.md -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_quotes_example.cmake)
endif()
