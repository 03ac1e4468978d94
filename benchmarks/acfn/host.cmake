# Gyro-noise-aware ACF benchmark (host, C): memory, bound, sensitivity MC, time vs frames.
add_executable(bench_acfn ${CMAKE_CURRENT_LIST_DIR}/bench_acfn.c)
target_include_directories(bench_acfn PRIVATE ${PROJECT_SOURCE_DIR}/tests/calib)
target_link_libraries(bench_acfn PRIVATE starcal m)
