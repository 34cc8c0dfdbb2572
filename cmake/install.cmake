# Installation: the mcgim command, the builder's and the engine's static libraries, their headers under
# include/mcgim, and the CMake package mcgim (lib/cmake/mcgim: targets mcgim::builder, mcgim::engine and the
# stage libraries mcgim::core ...). `cpack -G DEB` packs the same tree as a Debian package.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(MCGIM_LIBRARIES mcgim_core mcgim_image mcgim_metrics mcgim_mcz_bits mcgim_close_holes mcgim_chartify mcgim_parametrize mcgim_raster
  mcgim_pack mcgim_sample mcgim_optimize mcgim_build mcgim_report mcgim_scene mcgim_texture mcgim_builder mcgim_engine
  mcgim_shaders)
install(TARGETS ${MCGIM_LIBRARIES} EXPORT mcgimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${CMAKE_INSTALL_INCLUDEDIR}/mcgim)
install(FILES ${MCGIM_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mcgim)
install(EXPORT mcgimTargets NAMESPACE mcgim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mcgim)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/mcgimConfig.cmake.in
  ${PROJECT_BINARY_DIR}/mcgimConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mcgim)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mcgimConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mcgimConfig.cmake ${PROJECT_BINARY_DIR}/mcgimConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mcgim)
if(MCGIM_BUILD_APPS)
  # mcgim-draco-decode lives beside mcgim (mcgim bench compress runs it from there).
  install(TARGETS mcgim mcgim-draco-decode RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_PACKAGE_NAME mcgim)
set(CPACK_PACKAGE_VENDOR mcgim)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Multi-chart geometry images: builder, Vulkan engine and command line")
set(CPACK_PACKAGE_CONTACT "mcgim developers <mcgim@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
# Run-time libraries of the executables from dpkg-shlibdeps; the CMake package's dependencies by name.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libeigen3-dev, libopenexr-dev, libtinyobjloader-dev, libtinygltf-dev, \
nlohmann-json3-dev, libstb-dev, libtbb-dev, libzstd-dev, zlib1g-dev, libvulkan-dev, pkg-config")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "mesa-vulkan-drivers | vulkan-icd")
include(CPack)
