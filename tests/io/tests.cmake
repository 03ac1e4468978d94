# Dataset I/O host tests (host_tools/io). C++ only: they read and write files.
starcal_host_test(test_io_strict SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_io_strict.cpp
  LIBS starcal_host LABELS "io")
