# The warning set of STYLE.md for lib/ (C) and for host C++ code.
set(STARCAL_C_WARNINGS
    -pedantic -Wall -Wextra -Wshadow -Wconversion -Wdouble-promotion -Wcast-qual
    -Wstrict-prototypes -Wmissing-prototypes -Wvla -Wundef -Wswitch-enum -Wformat=2
    -Wnull-dereference)
if(STARCAL_WERROR)
  list(APPEND STARCAL_C_WARNINGS -Werror)
endif()
# -Wshadow=local: the C headers' `struct starcal_x` tags beside `starcal_x()` functions
# are a C idiom that plain -Wshadow reports in C++ as "hides constructor".
set(STARCAL_CXX_WARNINGS -Wall -Wextra -Wshadow=local -Wconversion)

# starcal_lib_warnings(target): strict C11 flags for library code.
function(starcal_lib_warnings target)
  target_compile_options(${target} PRIVATE ${STARCAL_C_WARNINGS})
endfunction()

# starcal_host_warnings(target): host C++/C tool flags.
function(starcal_host_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:${STARCAL_CXX_WARNINGS}>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>)
endfunction()
