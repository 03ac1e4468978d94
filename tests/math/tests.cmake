starcal_unit_test(test_math SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_math.c LABELS "math;firmware")
starcal_host_test(test_math_eigen SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_math_eigen.cpp
  LIBS Eigen3::Eigen LABELS "math")
starcal_unit_test(test_elem SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_elem.c LABELS "math;firmware")
starcal_host_test(test_elem_ulp SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_elem_ulp.cpp LABELS "math")
