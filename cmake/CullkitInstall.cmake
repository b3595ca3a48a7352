# Installs libraries, headers (<cullkit/...>) and a CMake package: find_package(cullkit) gives cullkit::*.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
get_property(cullkit_targets GLOBAL PROPERTY CULLKIT_EXPORTED_TARGETS)
install(TARGETS ${cullkit_targets} cullkit_build_flags EXPORT cullkitTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT cullkitTargets NAMESPACE cullkit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cullkit)
set(CULLKIT_CONFIG_WITH_EMBREE ${CULLKIT_WITH_EMBREE})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/cullkitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/cullkitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cullkit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cullkitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cullkitConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/cullkitConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cullkit)
