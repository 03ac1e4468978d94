starcal_unit_test(test_calib SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib.c LABELS "calib;firmware")
