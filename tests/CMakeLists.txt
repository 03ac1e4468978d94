# Host tests. Unit tests are CMocka executables, one per module, under tests/unit/;
# cross-checks against Eigen/OpenCV/Ceres live in tests/host/.
# Data the tests read (in the repo: samples of the independent simulator, real images).
set(STARCAL_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(STARCAL_SAMPLES_DIR ${STARCAL_TEST_DATA_DIR}/samples)
set(STARCAL_REAL_DIR ${STARCAL_TEST_DATA_DIR}/real)
set(STARCAL_SHARED_DIR ${STARCAL_TEST_DATA_DIR})  # holds samples/ and real/ like shared/

find_package(PkgConfig REQUIRED)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
find_package(Eigen3 3.3 REQUIRED CONFIG)

# Heap trap: every unit test links with --wrap for the allocator, so any malloc reached
# from lib/ (or test) code aborts the test. CMocka's own allocations happen inside its
# shared library and are not wrapped.
add_library(starcal_heap_trap STATIC ${CMAKE_CURRENT_SOURCE_DIR}/common/heap_trap.c)
target_link_options(starcal_heap_trap INTERFACE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=free)

# starcal_unit_test(<name> SOURCES <files> [LABELS <labels>])
function(starcal_unit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common
    ${PROJECT_SOURCE_DIR}/lib/src)
  target_link_libraries(${name} PRIVATE starcal PkgConfig::CMOCKA
    -Wl,--whole-archive starcal_heap_trap -Wl,--no-whole-archive m)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "unit;${ARG_LABELS}" TIMEOUT 300)
endfunction()

# starcal_host_test(<name> SOURCES <files> LIBS <libs> [LABELS <labels>])
function(starcal_host_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
  target_link_libraries(${name} PRIVATE starcal ${ARG_LIBS})
  starcal_host_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "host;${ARG_LABELS}" TIMEOUT 600)
endfunction()

# Every module's tests: tests/unit/<module>/CMakeLists.txt style fragments, or files.
file(GLOB STARCAL_TEST_FRAGMENTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/tests.cmake)
list(SORT STARCAL_TEST_FRAGMENTS)
foreach(frag IN LISTS STARCAL_TEST_FRAGMENTS)
  include(${frag})
endforeach()

# Test-command budget (issue #2: the README's test command within 20 minutes on two
# cores). Under ASan+UBSan (host-debug) these statistics-heavy tests take 65-170 s each
# (3-13x their release time; test_apparent_cli 146 s against 18 s); the release build
# runs them in the default set, and the sanitizers keep covering the same code through
# the unit, robustness and fuzz tests. In host-debug they are in the long set:
# ctest --test-dir build/host-debug -L long.
include(StarcalTestLabels)
if(STARCAL_SANITIZE)
  starcal_label_long(test_real_calibrate test_calibrate_cli test_centroid_stats
                     test_catalog_hip2 test_calib_ceres test_sim_gyro test_apparent_cli)
endif()
