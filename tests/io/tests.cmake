# Dataset I/O host tests (host_tools/io). C++ only: they read and write files.
starcal_host_test(test_io_strict SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_io_strict.cpp
  LIBS starcal_host LABELS "io")

# The shared sample and real datasets (read unchanged, written, read back).
# STARCAL_SHARED_DIR: the shared folder beside the main repo (or beside a worktree's parent).
set(STARCAL_SHARED_DIR "" CACHE PATH "folder holding samples/ and real/ datasets (CONVENTIONS §5)")
if(NOT STARCAL_SHARED_DIR)
  foreach(_c ${PROJECT_SOURCE_DIR}/../shared ${PROJECT_SOURCE_DIR}/../../shared)
    if(EXISTS ${_c}/samples/paper_sample/sensor.json)
      get_filename_component(_c ${_c} ABSOLUTE)
      set(STARCAL_SHARED_DIR ${_c} CACHE PATH
          "folder holding samples/ and real/ datasets (CONVENTIONS §5)" FORCE)
      break()
    endif()
  endforeach()
endif()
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

# docs/datasets.md's worked examples read as the page says.
starcal_host_test(test_io_docs SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_io_docs.cpp
  LIBS starcal_host LABELS "io")
target_compile_definitions(test_io_docs PRIVATE STARCAL_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
