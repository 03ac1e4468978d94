# Simulator host tests (host_tools/sim): geometry against an independent CONVENTIONS
# formula, gyro integration and noise statistics, rendered frames, and the comparison
# with the independent simulator's samples.
if(TARGET starcal_host AND TARGET starcal_catgen)
  set(_sim_tests test_sim_geometry test_sim_gyro test_sim_render test_sim_apparent)
  # Samples of the independent simulator, kept in the repository (tests/data/samples).
  set(_sim_samples ${PROJECT_SOURCE_DIR}/tests/data/samples)
  if(EXISTS ${_sim_samples}/paper_sample/centroids.csv)
    list(APPEND _sim_tests test_sim_samples)
  endif()
  foreach(_t ${_sim_tests})
    starcal_host_test(${_t} SOURCES ${CMAKE_CURRENT_LIST_DIR}/${_t}.cpp
      LIBS starcal_host starcal_catgen Eigen3::Eigen LABELS "sim")
    target_include_directories(${_t} PRIVATE ${CMAKE_CURRENT_LIST_DIR})
    target_compile_definitions(${_t} PRIVATE
      STARCAL_SIM_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data"
      STARCAL_SAMPLES_DIR="${_sim_samples}")
  endforeach()
endif()

if(TARGET starcal_host AND TARGET starcal_cli)
  starcal_host_test(test_sim_cli SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_sim_cli.cpp
    LIBS starcal_host LABELS "sim;cli")
  target_include_directories(test_sim_cli PRIVATE ${CMAKE_CURRENT_LIST_DIR})
  target_compile_definitions(test_sim_cli PRIVATE STARCAL_CLI_PATH="$<TARGET_FILE:starcal_cli>")
  add_dependencies(test_sim_cli starcal_cli)
endif()
