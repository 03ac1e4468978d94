# cmake --install: library, headers, CMake package (find_package(starcal) ->
# starcal::starcal) and, from host_tools/, the tools under bin/.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS starcal starcal_port starcal_port_headers
  EXPORT starcalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/lib/include/ ${PROJECT_SOURCE_DIR}/port/include/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(EXPORT starcalTargets NAMESPACE starcal::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/starcal)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/starcalConfig.cmake.in
  ${PROJECT_BINARY_DIR}/starcalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/starcal)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/starcalConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/starcalConfig.cmake
  ${PROJECT_BINARY_DIR}/starcalConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/starcal)
