# Host benchmarks: every benchmarks/<module>/host.cmake fragment (firmware benchmarks are
# benchmarks/<module>/firmware.cmake, included by tests/firmware in cross builds).
file(GLOB STARCAL_BENCH_HOST_FRAGMENTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/host.cmake)
list(SORT STARCAL_BENCH_HOST_FRAGMENTS)
foreach(frag IN LISTS STARCAL_BENCH_HOST_FRAGMENTS)
  include(${frag})
endforeach()
