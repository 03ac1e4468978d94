starcal_unit_test(test_gyro SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_gyro.c LABELS "gyro;firmware")
