# Installs libraries, headers (<cullkit/...>) and a CMake package split into components:
#   find_package(cullkit COMPONENTS culling)  cullkit::scene, ::spatial, ::raster, ::culling
#                                             (needs GLM, TBB, meshoptimizer only)
#   ... COMPONENTS gltf                       + cullkit::gltf (tinygltf, nlohmann-json, draco)
#   ... COMPONENTS oracle                     + cullkit::oracle (Embree 3)
#   find_package(cullkit)                     every component and the umbrella cullkit::cullkit
# Each component is its own export set, so a component's dependencies are looked for only when
# it is requested.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(cullkit_component_culling cullkit_scene cullkit_spatial cullkit_raster cullkit_culling cullkit_build_flags)
set(cullkit_component_gltf cullkit_gltf)
set(cullkit_component_oracle cullkit_oracle)
set(cullkit_component_all cullkit_all)
set(cullkit_components culling gltf)
if(CULLKIT_WITH_EMBREE)
  list(APPEND cullkit_components oracle)
endif()
list(APPEND cullkit_components all)
# Every exported library must belong to a component (a new module is not silently left out).
get_property(cullkit_targets GLOBAL PROPERTY CULLKIT_EXPORTED_TARGETS)
foreach(target IN LISTS cullkit_targets)
  set(assigned FALSE)
  foreach(component IN LISTS cullkit_components)
    if(target IN_LIST cullkit_component_${component})
      set(assigned TRUE)
    endif()
  endforeach()
  if(NOT assigned)
    message(FATAL_ERROR "exported target ${target} belongs to no package component (cmake/CullkitInstall.cmake)")
  endif()
endforeach()
foreach(component IN LISTS cullkit_components)
  if(component STREQUAL "all")
    set(export_name cullkitTargets)
  else()
    string(SUBSTRING ${component} 0 1 first)
    string(TOUPPER ${first} first)
    string(SUBSTRING ${component} 1 -1 rest)
    set(export_name cullkit${first}${rest}Targets)
  endif()
  install(TARGETS ${cullkit_component_${component}} EXPORT ${export_name}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT ${export_name} NAMESPACE cullkit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cullkit)
endforeach()
set(CULLKIT_CONFIG_WITH_EMBREE ${CULLKIT_WITH_EMBREE})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/cullkitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/cullkitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cullkit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cullkitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cullkitConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/cullkitConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cullkit)
