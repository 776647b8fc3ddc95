# Warnings, -Werror and sanitizers for every gist target: call gist_target_options(tgt).
include_guard(GLOBAL)

# Precompiled headers: the third-party headers most sources include, which a
# translation unit otherwise spends 30-40% (Release) or ~20% (ASan) of its
# compile time parsing. One PCH per target, built with that target's own flags,
# so no flag has to match across targets. gist_core's own project build (the
# core_builds_alone test) never uses it, so that build still proves every core
# source includes what it needs. Only headers every gist target can see (via
# gist_core's public Eigen, OpenCV and nlohmann-json) belong here; test
# binaries add GoogleTest (tests/CMakeLists.txt). Measured on GCC 12 (same
# flags, one TU at a time): harness/src/map_command.cc 24.8 -> 16.3 s,
# gist_core/src/semantic/zones.cc 8.9 -> 6.8 s user time at -O3; each PCH costs
# about one such TU to build and ~200 MB of disk. Off by default (turning it on
# rebuilds everything); scripts/test.sh turns it on for its fresh builds.
option(GIST_PRECOMPILE_HEADERS "Precompile the heavy third-party headers of every gist target" OFF)
set(GIST_PRECOMPILED_HEADERS
    <algorithm> <array> <chrono> <cmath> <cstdint> <cstdio> <filesystem> <fstream>
    <functional> <limits> <map> <memory> <mutex> <optional> <set> <sstream> <string>
    <string_view> <thread> <utility> <vector>
    <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp> <opencv2/core.hpp> <opencv2/imgproc.hpp>)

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
  if(GIST_PRECOMPILE_HEADERS)
    target_precompile_headers(${target} PRIVATE ${GIST_PRECOMPILED_HEADERS})
  endif()
endfunction()

if(GIST_SANITIZE)
  add_compile_options(-fsanitize=${GIST_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GIST_SANITIZE})
endif()
