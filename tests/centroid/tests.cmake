starcal_unit_test(test_centroid SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_centroid.c
  LABELS "centroid;firmware")
