starcal_unit_test(test_sensor_apparent SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_sensor_apparent.c
  LABELS "sensor;firmware")
