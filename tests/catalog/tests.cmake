# lib/catalog tests.
# test_catalog (CMocka, also firmware): compiled-in blob test_catalog_blob.inc, made by
#   build/bin/catalog_gen --mag-limit 3.0 --max-pair-deg 20 --cell-deg 10 --kvec-bins 64 \
#     --c-source tests/catalog/test_catalog_blob.inc --c-symbol starcal_test_catalog_blob
# (test_catalog_hip2 fails if it no longer matches what catalog_gen builds).
starcal_unit_test(test_catalog SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_catalog.c
  LABELS "catalog;firmware")

# Host: default blob and hip2.dat against independent computations.
if(TARGET starcal_catalog_default)
  starcal_host_test(test_catalog_hip2 SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_catalog_hip2.cpp
    LIBS starcal_catgen starcal_catalog_default starcal_catalog_default_blob Eigen3::Eigen LABELS "catalog")
  target_include_directories(test_catalog_hip2 PRIVATE ${CMAKE_CURRENT_LIST_DIR})
  target_compile_definitions(test_catalog_hip2 PRIVATE CATALOG_GEN_EXE="$<TARGET_FILE:catalog_gen>")
  add_dependencies(test_catalog_hip2 catalog_gen)
endif()
