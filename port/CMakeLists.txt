# Platform layer. The library's only platform dependency is port/include/starcal_port.h;
# each port provides the hook implementations as the starcal_port library.
add_library(starcal_port_headers INTERFACE)
target_include_directories(starcal_port_headers INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)

if(CMAKE_CROSSCOMPILING)
  add_subdirectory(cortex-m)
else()
  add_library(starcal_port STATIC host/starcal_port_host.c)
  target_link_libraries(starcal_port PUBLIC starcal_port_headers)
  starcal_lib_warnings(starcal_port)
endif()
