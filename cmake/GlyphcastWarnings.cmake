# Warnings are PRIVATE to each glyphcast target, so they never leak to code that links it.
function(glyphcast_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual)
  if(GLYPHCAST_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
