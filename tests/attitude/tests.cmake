starcal_unit_test(test_attitude SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_attitude.c LABELS "attitude;firmware")
