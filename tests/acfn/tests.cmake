starcal_unit_test(test_acfn SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_acfn.c LABELS "acfn;firmware")
