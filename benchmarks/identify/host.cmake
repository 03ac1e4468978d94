# Host benchmark of lib/identify (see RESULTS.md for the commands).
if(TARGET starcal_host AND TARGET starcal_catgen)
  add_executable(bench_identify ${CMAKE_CURRENT_LIST_DIR}/bench_identify.cpp)
  target_link_libraries(bench_identify PRIVATE starcal_host starcal_catgen)
  starcal_host_warnings(bench_identify)
  set_target_properties(bench_identify PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()
