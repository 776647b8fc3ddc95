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

# Unity builds: each target's sources compiled in batches of 8 per compiler
# run, so the headers they share are parsed and their templates instantiated
# once a batch instead of once a file (gist_core and its tests under ASan:
# 4.0 -> 2.8 min on 2 cores). scripts/test.sh builds the sanitizer build so,
# and the Release build's test binaries (GIST_UNITY_TESTS); the Release
# libraries and `gist` stay one file at a time, which proves each source
# includes what it uses. A source whose file-local helpers share a name with
# another source's of the same target is marked with gist_compile_alone()
# and keeps its own compiler run.
option(GIST_UNITY_BUILD "Compile each gist target's sources in batches (unity build)" OFF)
option(GIST_UNITY_TESTS "Compile the test binaries' sources in batches (unity build)" OFF)

function(gist_unity target)
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  # In a batch every source but the batch file counts as a header, so a
  # file-local type used by a member of a named one would be reported; and
  # GCC 12 at -O3 sees impossible std::string copy bounds in the larger
  # batches (-Wstringop-overflow and -Wrestrict false positives, GCC bugs
  # 105329, 105651).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-subobject-linkage -Wno-stringop-overflow -Wno-restrict)
  endif()
endfunction()

function(gist_compile_alone)
  set_source_files_properties(${ARGN} DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                              PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endfunction()

function(gist_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic
                                           -Wnon-virtual-dtor -Wno-missing-field-initializers)
  # Clang's nearest to GCC's -Wshadow=local (the fuzz build, GIST_FUZZ).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wshadow=local)
  else()
    target_compile_options(${target} PRIVATE -Wshadow-uncaptured-local)
  endif()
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
  if(GIST_UNITY_BUILD)
    gist_unity(${target})
  endif()
endfunction()

# Clang before 19 announces C++20 concepts as unfinished (__cpp_concepts
# 201907L) and libstdc++'s <expected> hides std::expected unless it is
# 202002L. Clang 16 has what that header needs (P0848, conditionally trivial
# special members; Clang 14 and 15 do not), so the macro is raised there.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 19)
  if(CMAKE_CXX_COMPILER_VERSION VERSION_LESS 16)
    message(FATAL_ERROR "Clang ${CMAKE_CXX_COMPILER_VERSION} cannot compile libstdc++'s std::expected; "
                        "use Clang 16 or later (Debian 12: apt-get install clang-16)")
  endif()
  add_compile_options(-D__cpp_concepts=202002L -Wno-builtin-macro-redefined -Wno-macro-redefined)
endif()

# libFuzzer targets (fuzz/): every gist target gets libFuzzer's coverage
# instrumentation, and the sanitizers default to ASan + UBSan.
if(GIST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GIST_FUZZ needs Clang (CXX=clang++-16)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  if(NOT GIST_SANITIZE)
    set(GIST_SANITIZE address,undefined)
  endif()
endif()

if(GIST_SANITIZE)
  add_compile_options(-fsanitize=${GIST_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GIST_SANITIZE})
endif()
