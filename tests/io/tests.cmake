# Dataset I/O host tests (host_tools/io). C++ only: they read and write files.
starcal_host_test(test_io_strict SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_io_strict.cpp
  LIBS starcal_host LABELS "io")

# The shared sample and real datasets (read unchanged, written, read back).
set(STARCAL_SHARED_DIR "/work/shared" CACHE PATH "Shared sample/real datasets (CONVENTIONS §5)")
if(EXISTS "${STARCAL_SHARED_DIR}/samples/paper_sample/sensor.json")
  starcal_host_test(test_io_roundtrip SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_io_roundtrip.cpp
    LIBS starcal_host LABELS "io")
  starcal_host_test(test_io_image SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_io_image.cpp
    LIBS starcal_host LABELS "io;opencv")
  target_compile_definitions(test_io_roundtrip PRIVATE
    STARCAL_SHARED_DIR="${STARCAL_SHARED_DIR}")
  target_compile_definitions(test_io_image PRIVATE STARCAL_SHARED_DIR="${STARCAL_SHARED_DIR}")
else()
  message(STATUS "io: ${STARCAL_SHARED_DIR} has no sample datasets; "
                 "test_io_roundtrip is not built")
endif()
