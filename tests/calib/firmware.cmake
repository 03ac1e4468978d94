# Firmware image of the calibration unit test: it includes calib_sim.h from this folder.
target_include_directories(${SC_FW_TARGET} PRIVATE ${PROJECT_SOURCE_DIR}/tests/calib)
