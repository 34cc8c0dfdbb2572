find_package(GTest REQUIRED)
include(GoogleTest)

# mcgim_test(name LIBS...): tests/test_<name>.cpp linked with the given libraries.
function(mcgim_test name)
  add_executable(test_${name} test_${name}.cpp ${MCGIM_TEST_EXTRA_${name}})
  target_link_libraries(test_${name} PRIVATE ${ARGN} mcgim_fixtures GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_${name} PRIVATE
    MCGIM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets"
    MCGIM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    MCGIM_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
  mcgim_warnings(test_${name})
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/output)

mcgim_test(mesh_io mcgim_core)

# The command line, run as a user would (needs the apps).
if(TARGET mcgim)
  mcgim_test(cli mcgim_engine)
  target_compile_definitions(test_cli PRIVATE MCGIM_EXE="$<TARGET_FILE:mcgim>")
  add_dependencies(test_cli mcgim)
  mcgim_test(batch mcgim_image)
  target_compile_definitions(test_batch PRIVATE MCGIM_EXE="$<TARGET_FILE:mcgim>")
  add_dependencies(test_batch mcgim)
  mcgim_test(debug_files mcgim_debug_files)
endif()
mcgim_test(chartify mcgim_chartify)
mcgim_test(close_holes mcgim_close_holes)
mcgim_test(image mcgim_image)
mcgim_test(mcz mcgim_mcz_bits mcgim_image)
mcgim_test(sample_zipper mcgim_sample mcgim_metrics mcgim_frozen_stages)
mcgim_test(parametrize mcgim_parametrize)
mcgim_test(metrics mcgim_metrics mcgim_image)
mcgim_test(pack mcgim_pack)
mcgim_test(engine mcgim_engine_bench mcgim_image)
mcgim_test(optimize mcgim_build)
mcgim_test(levels mcgim_build)
mcgim_test(scene mcgim_scene)
if(TARGET mcgim_viewer)  # the viewer (apps/viewer): window tests start their own Xvfb when DISPLAY is unset
  mcgim_test(viewer mcgim_viewer)
  mcgim_test(texture mcgim_viewer mcgim_engine mcgim_builder)  # includes the viewer's texture mode
endif()
mcgim_test(robust mcgim_build mcgim_engine mcgim_frozen_stages)
mcgim_test(scene_gpu mcgim_engine mcgim_image)

# ./run.sh results' scripts on one fast step (needs the mcgim command).
if(TARGET mcgim)
  add_test(NAME Tools.ResultsAreTheMeasuredJsonAndListWhatWasNotMeasured
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tools/results_check.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/results-check)
  set_tests_properties(Tools.ResultsAreTheMeasuredJsonAndListWhatWasNotMeasured PROPERTIES TIMEOUT 300)
endif()

# The installed tree, the Debian package and add_subdirectory, each consumed by examples/consumer.
if(TARGET mcgim AND MCGIM_INSTALL AND NOT MCGIM_SANITIZE)
  foreach(pair "install:ConsumerLinksTheInstalledPackage" "deb:DebPackageHoldsTheCommandAndTheCMakePackage"
               "subdirectory:ConsumerBuildsMcgimThroughAddSubdirectory")
    string(REPLACE ":" ";" pair ${pair})
    list(GET pair 0 mode)
    list(GET pair 1 name)
    add_test(NAME Install.${name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/consumer.sh ${mode} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                     ${CMAKE_CURRENT_BINARY_DIR}/install-${mode})
    # COST: the longest (add_subdirectory builds the libraries again) starts first, beside the others.
    set_tests_properties(Install.${name} PROPERTIES TIMEOUT 1200 FAIL_REGULAR_EXPRESSION "Validation|VUID" COST 1000)
  endforeach()
endif()
