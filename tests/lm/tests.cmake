starcal_unit_test(test_lm SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lm.c LABELS "lm;firmware")
