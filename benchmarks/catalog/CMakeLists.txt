# Catalogue benchmarks (host). Added from catalog_gen/CMakeLists.txt; guarded so a
# benchmarks/CMakeLists.txt that also adds this directory does not define it twice.
if(TARGET bench_catalog OR NOT TARGET starcal_catalog_default)
  return()
endif()
add_executable(bench_catalog ${CMAKE_CURRENT_LIST_DIR}/bench_catalog.cpp)
target_link_libraries(bench_catalog PRIVATE starcal starcal_catalog_default)
starcal_host_warnings(bench_catalog)
set_target_properties(bench_catalog PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
