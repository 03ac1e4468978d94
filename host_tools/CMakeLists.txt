# Host tools (C++17): dataset I/O, simulator, reports/plots, and the `starcal` CLI.
# They link the same `starcal` library target as the firmware.
find_package(Eigen3 3.3 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

# Host support library: every .cpp under io/, sim/, report/ (each subsystem owns its
# folder; adding a file needs no edit here).
file(GLOB STARCAL_HOST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cpp)
if(STARCAL_HOST_SOURCES)
  add_library(starcal_host STATIC ${STARCAL_HOST_SOURCES})
  set(_vis PUBLIC)
  starcal_host_warnings(starcal_host)
else()
  add_library(starcal_host INTERFACE)
  set(_vis INTERFACE)
endif()
target_include_directories(starcal_host ${_vis} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(starcal_host ${_vis} starcal Eigen3::Eigen
  nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
# The simulator reads Hipparcos-2 through the catalogue's host library.
if(TARGET starcal_catgen)
  target_link_libraries(starcal_host ${_vis} starcal_catgen)
endif()

# The CLI: main.cpp dispatches to subcommands; each cmd_*.cpp registers itself.
file(GLOB STARCAL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(starcal_cli ${STARCAL_CLI_SOURCES})
set_target_properties(starcal_cli PROPERTIES OUTPUT_NAME starcal
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(starcal_cli PRIVATE starcal_host)
starcal_host_warnings(starcal_cli)
# `starcal identify` builds or finds its catalogue through the catalogue's host library.
if(TARGET starcal_catgen)
  target_link_libraries(starcal_cli PRIVATE starcal_catgen)
endif()
install(TARGETS starcal_cli RUNTIME DESTINATION bin)
