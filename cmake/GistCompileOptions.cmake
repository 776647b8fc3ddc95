# Warnings, -Werror and sanitizers for every gist target: call gist_target_options(tgt).
include_guard(GLOBAL)

function(gist_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local
                                           -Wnon-virtual-dtor -Wno-missing-field-initializers)
  # GCC 12 at -O3 reports std::string members of aggregates as maybe-uninitialized
  # when they are not (GCC bug 105562 and relatives); the warning stays off.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(GIST_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(GIST_SANITIZE)
  add_compile_options(-fsanitize=${GIST_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GIST_SANITIZE})
endif()
