# libFuzzer targets (issue #10; docs/robustness.md, scripts/fuzz.sh). Built only with
# -DSTARCAL_FUZZ=ON and Clang, in their own build directory (scripts/fuzz.sh configures
# build/fuzz with -fsanitize=fuzzer-no-link,address,undefined for every object so that
# lib/ is coverage-instrumented). Not part of the default or firmware builds.
option(STARCAL_FUZZ "Build the libFuzzer targets (Clang only)" OFF)
if(STARCAL_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "STARCAL_FUZZ needs Clang (scripts/fuzz.sh sets it)")
  endif()
  set(_fz_dir ${CMAKE_CURRENT_LIST_DIR})
  foreach(t fuzz_centroid fuzz_catalog_blob fuzz_calib_blob fuzz_sensor_seq)
    add_executable(${t} ${_fz_dir}/${t}.c)
    target_link_libraries(${t} PRIVATE starcal m)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  add_executable(fuzz_sensor_feed ${_fz_dir}/fuzz_sensor_seq.c)
  target_compile_definitions(fuzz_sensor_feed PRIVATE FZ_FEED_ONLY=1)
  target_link_libraries(fuzz_sensor_feed PRIVATE starcal m)
  target_link_options(fuzz_sensor_feed PRIVATE -fsanitize=fuzzer,address,undefined)
  if(TARGET starcal_host)
    add_executable(fuzz_dataset ${_fz_dir}/fuzz_dataset.cpp)
    target_link_libraries(fuzz_dataset PRIVATE starcal_host)
    target_link_options(fuzz_dataset PRIVATE -fsanitize=fuzzer,address,undefined)
  endif()
  add_custom_target(starcal_fuzzers DEPENDS fuzz_centroid fuzz_catalog_blob fuzz_calib_blob
    fuzz_sensor_seq fuzz_sensor_feed $<$<TARGET_EXISTS:starcal_host>:fuzz_dataset>)
endif()
