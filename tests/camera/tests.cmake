starcal_unit_test(test_camera SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_camera.c LABELS "camera;firmware")
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
starcal_host_test(test_camera_opencv SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_camera_opencv.cpp
  LIBS opencv_core opencv_calib3d LABELS "camera;opencv")
