starcal_unit_test(test_acfn SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_acfn.c LABELS "acfn;firmware")
starcal_unit_test(test_acfn_calib SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_acfn_calib.c LABELS "acfn;firmware")
