# starcal_label_long(<test>...): add the CTest label `long` to each named test of the
# current directory that exists (the long set runs outside the README's test command:
# ctest -L long). Used where a test is too slow for the 20-minute budget in one build
# flavour only (ASan host build, software-double M4F) but stays in the others.
function(starcal_label_long)
  foreach(t IN LISTS ARGN)
    if(TEST ${t})
      get_test_property(${t} LABELS labels)
      set_tests_properties(${t} PROPERTIES LABELS "${labels};long")
    endif()
  endforeach()
endfunction()
