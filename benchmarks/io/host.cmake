# Host benchmark of the dataset readers (see RESULTS.md for the command).
add_executable(bench_io_read ${CMAKE_CURRENT_LIST_DIR}/bench_io_read.cpp)
target_link_libraries(bench_io_read PRIVATE starcal_host)
starcal_host_warnings(bench_io_read)
