# Strict warnings for demoseg's own targets only (third-party headers come in as SYSTEM includes).
function(demoseg_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()
