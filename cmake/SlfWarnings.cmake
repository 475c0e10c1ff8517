# slf_target_defaults(<target>): the warning set every slf target is clean under.
function(slf_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  target_compile_features(${target} PUBLIC cxx_std_20)
endfunction()
