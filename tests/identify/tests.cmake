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
# End to end through the CLI: samples (when found), a generated set with the issue's
# worst disturbances in the default run, and 10,000-frame sets labelled `long`.
if(TARGET starcal_cli AND TARGET starcal_catalog_default)
  add_executable(test_identify_e2e ${CMAKE_CURRENT_LIST_DIR}/test_identify_e2e.cpp)
  target_link_libraries(test_identify_e2e PRIVATE starcal_host starcal_catalog_default
    Eigen3::Eigen)
  target_include_directories(test_identify_e2e PRIVATE ${CMAKE_CURRENT_LIST_DIR})
  target_compile_definitions(test_identify_e2e PRIVATE
    STARCAL_CLI="$<TARGET_FILE:starcal_cli>"
    STARCAL_SAMPLES_DIR="${STARCAL_SAMPLES_DIR}"
    STARCAL_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/identify_out")
  starcal_host_warnings(test_identify_e2e)
  add_dependencies(test_identify_e2e starcal_cli)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/identify_out)
  set(_id_hard ${CMAKE_CURRENT_LIST_DIR}/data/lis_hard.json)
  if(STARCAL_SAMPLES_DIR)
    add_test(NAME test_identify_samples COMMAND test_identify_e2e samples)
    set_tests_properties(test_identify_samples PROPERTIES LABELS "host;identify" TIMEOUT 300)
  endif()
  # Default run: 150 frames of the worst disturbances (about 5 s of CPU).
  add_test(NAME test_identify_hard COMMAND test_identify_e2e sim hard150 150 11 0.98
    --scenario ${_id_hard})
  set_tests_properties(test_identify_hard PROPERTIES LABELS "host;identify" TIMEOUT 300)
  # hard10k frame 4071 (seed 2): 7 true stars and 5 false spots, once solved with a false
  # spot near the corner absorbed by the distortion terms of the local fit (fixed by the
  # few-star width bound of lost in space, docs/identify.md). One frame: under a second.
  add_test(NAME test_identify_regress_f4071 COMMAND test_identify_e2e regress f4071
    ${CMAKE_CURRENT_LIST_DIR}/data/hard10k_f4071)
  set_tests_properties(test_identify_regress_f4071 PROPERTIES LABELS "host;identify"
    TIMEOUT 60)
  # hard10k frame 319 (seed 2): 11 true stars and 5 false spots; with the radius-dependent
  # pair windows a triangle of the upper half was accepted with 6 stars after the
  # photometric check removed a false corner spot that had bent the fit (the 5 others
  # outside the tight gate): all pairs right, the attitude 1.12 times the bound. The
  # recovery round of the acceptance now finds all 11 (docs/identify.md). Under a second.
  add_test(NAME test_identify_regress_f319 COMMAND test_identify_e2e regress f319
    ${CMAKE_CURRENT_LIST_DIR}/data/hard10k_f319)
  set_tests_properties(test_identify_regress_f319 PROPERTIES LABELS "host;identify"
    TIMEOUT 60)
  # lis10k frame 6433 (preset lis, seed 1): a false spot 0.09 mag from and inside the
  # tight gate of an undetected Hp 5.8 star near the corner, once tied to it next to 25
  # true stars: geometry and the configured 1 mag cannot tell it; the tolerance tightened
  # by the frame's own photometric scatter (0.0003 mag) does (docs/identify.md,
  # "Photometric check"). One frame: under a second.
  add_test(NAME test_identify_regress_f6433 COMMAND test_identify_e2e regress f6433
    ${CMAKE_CURRENT_LIST_DIR}/data/lis10k_f6433)
  set_tests_properties(test_identify_regress_f6433 PROPERTIES LABELS "host;identify"
    TIMEOUT 60)
  # The issue's 10,000 frames: the lis preset, and the worst disturbances.
  add_test(NAME test_identify_lis10k COMMAND test_identify_e2e sim lis10k 10000 1 0.995
    --preset lis)
  add_test(NAME test_identify_hard10k COMMAND test_identify_e2e sim hard10k 10000 2 0.995
    --scenario ${_id_hard})
  set_tests_properties(test_identify_lis10k test_identify_hard10k PROPERTIES
    LABELS "host;identify;long" TIMEOUT 3600)
  foreach(_t test_identify_samples test_identify_hard test_identify_regress_f4071
      test_identify_regress_f319 test_identify_regress_f6433 test_identify_lis10k
      test_identify_hard10k)
    if(TEST ${_t})
      set_tests_properties(${_t} PROPERTIES PASS_REGULAR_EXPRESSION "ALL PASS")
    endif()
  endforeach()
endif()
