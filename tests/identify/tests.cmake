# Identification tests: the firmware-clean unit test (synthetic sky built in the test) and
# the end-to-end host test of `starcal identify` on the independent simulator's samples.
starcal_unit_test(test_identify SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_identify.c
  LABELS "identify;firmware")

if(NOT STARCAL_SAMPLES_DIR)
  foreach(_c ${PROJECT_SOURCE_DIR}/../shared/samples ${PROJECT_SOURCE_DIR}/../../shared/samples)
    if(EXISTS ${_c}/paper_sample/centroids.csv)
      get_filename_component(_c ${_c} ABSOLUTE)
      set(STARCAL_SAMPLES_DIR ${_c} CACHE PATH "directory holding paper_sample/ and lis_sample/" FORCE)
      break()
    endif()
  endforeach()
endif()
if(TARGET starcal_cli AND TARGET starcal_catalog_default AND STARCAL_SAMPLES_DIR)
  add_executable(test_identify_samples ${CMAKE_CURRENT_LIST_DIR}/test_identify_samples.cpp)
  target_link_libraries(test_identify_samples PRIVATE starcal_host starcal_catalog_default
    Eigen3::Eigen)
  target_include_directories(test_identify_samples PRIVATE ${CMAKE_CURRENT_LIST_DIR})
  target_compile_definitions(test_identify_samples PRIVATE
    STARCAL_CLI="$<TARGET_FILE:starcal_cli>"
    STARCAL_SAMPLES_DIR="${STARCAL_SAMPLES_DIR}"
    STARCAL_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/identify_out")
  starcal_host_warnings(test_identify_samples)
  add_dependencies(test_identify_samples starcal_cli)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/identify_out)
  add_test(NAME test_identify_samples COMMAND test_identify_samples)
  set_tests_properties(test_identify_samples PROPERTIES LABELS "host;identify"
    TIMEOUT 300 PASS_REGULAR_EXPRESSION "ALL PASS")
endif()
