starcal_unit_test(test_window SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_window.c LABELS "window;firmware")
