# Real night-sky images (tests/data/real) through the CLI (test_real_images.py):
#  test_real_calibrate: BA plate scale vs the reference WCS scale (like for like, 0.5 %),
#    residual plots written, and a 16-bit TIFF frame read through the full path;
#  test_real_identify: lost-in-space on every reference frame with the attitude within
#    max(1', 5 sigma) of the reference WCS like for like (its directions of the same
#    spots, fitted with the sensor.json camera; issue #9; all 18 reference frames meet it
#    since branch realsky3, feb16 with the centroider's fragment joining, see
#    benchmarks/real/RESULTS.md; a reference WCS that does not fit the stars is checked to
#    be so, with numbers); in the default set since it is green (3 s).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(real_png_to_tiff16 ${CMAKE_CURRENT_LIST_DIR}/real_png_to_tiff16.cpp)
target_link_libraries(real_png_to_tiff16 PRIVATE opencv_core opencv_imgcodecs)
starcal_host_warnings(real_png_to_tiff16)
# feb16 has its own entry (test_real_calibrate_feb16) so that each stays well under a
# minute; it was out while the photometric check left only 1 of its 6 frames identified
# (5 of 6 with the check configured off for its processed images, --photometric-tol-mag 0;
# 6 of 6 since the centroider joins its trail fragments, join gap 3 px from sensor.json;
# benchmarks/real/RESULTS.md).
add_test(NAME test_real_calibrate
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_real_images.py
          $<TARGET_FILE:starcal_cli> $<TARGET_FILE:real_png_to_tiff16>
          ${CMAKE_CURRENT_LIST_DIR}/../data/real ${CMAKE_CURRENT_BINARY_DIR}/real_calibrate
          calibrate granasat openstartracker_may8_0.1sec_gain40)
add_test(NAME test_real_calibrate_feb16
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_real_images.py
          $<TARGET_FILE:starcal_cli> $<TARGET_FILE:real_png_to_tiff16>
          ${CMAKE_CURRENT_LIST_DIR}/../data/real ${CMAKE_CURRENT_BINARY_DIR}/real_calibrate_feb16
          calibrate-no-tiff openstartracker_feb16)
add_test(NAME test_real_identify
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_real_images.py
          $<TARGET_FILE:starcal_cli> $<TARGET_FILE:real_png_to_tiff16>
          ${CMAKE_CURRENT_LIST_DIR}/../data/real ${CMAKE_CURRENT_BINARY_DIR}/real_identify
          identify)
set_tests_properties(test_real_calibrate test_real_calibrate_feb16 PROPERTIES
  LABELS "cli;real;integration" TIMEOUT 900)
# test_real_identify reads Hipparcos-2 (the file catalog_gen builds from) for the stars of
# reference frames whose WCS is checked unusable (REF_WCS_UNUSABLE in the script).
set_tests_properties(test_real_identify PROPERTIES LABELS "cli;real;integration" TIMEOUT 900
  ENVIRONMENT "STARCAL_HIP2_DAT=${STARCAL_HIP2_DAT}")
