# Host benchmark of lib/gyro and lib/window (see RESULTS.md for the command).
add_executable(bench_gyro ${CMAKE_CURRENT_LIST_DIR}/bench_gyro.c)
target_link_libraries(bench_gyro PRIVATE starcal m)
set_target_properties(bench_gyro PROPERTIES C_EXTENSIONS OFF)
starcal_host_warnings(bench_gyro)
