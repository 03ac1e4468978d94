# The flight library: strict C11, libm and the port header only, no heap.
file(GLOB STARCAL_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
if(CMAKE_CROSSCOMPILING)
  # Status text is a host convenience; firmware reports the numeric code.
  list(REMOVE_ITEM STARCAL_LIB_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/status_str.c)
endif()

add_library(starcal STATIC ${STARCAL_LIB_SOURCES})
add_library(starcal::starcal ALIAS starcal)
target_include_directories(starcal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_include_directories(starcal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(starcal PUBLIC starcal_port_headers)
if(TARGET starcal_port)
  target_link_libraries(starcal PUBLIC starcal_port)
endif()
target_compile_features(starcal PUBLIC c_std_11)
set_target_properties(starcal PROPERTIES C_EXTENSIONS OFF)
# -ffp-contract=off keeps host and Cortex-M results bit-identical.
target_compile_options(starcal PRIVATE -ffp-contract=off -fstack-usage)
# GCC's call graph with stack sizes (*.ci next to each object) for the worst-case stack
# of every public entry point (scripts/stack_bound.py, docs/robustness.md).
if(CMAKE_C_COMPILER_ID STREQUAL "GNU" AND CMAKE_C_COMPILER_VERSION VERSION_GREATER_EQUAL 10)
  target_compile_options(starcal PRIVATE -fcallgraph-info=su)
endif()
starcal_lib_warnings(starcal)
target_link_libraries(starcal PUBLIC m)
