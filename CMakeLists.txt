cmake_minimum_required(VERSION 3.25)
project(gist VERSION 0.1.0 DESCRIPTION "GIST: grounded intelligent semantic topology" LANGUAGES CXX)

option(GIST_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GIST_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(GIST_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(GIST_CORE_ONLY "Build gist_core and its tests alone (proves the core needs no simulator)" OFF)
set(GIST_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(GIST_FUZZ "Build the libFuzzer targets of fuzz/ (Clang >= 16; every target under ASan + UBSan with coverage)" OFF)

set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GistCompileOptions)
include(GistDependencies)

add_subdirectory(gist_core)
if(NOT GIST_CORE_ONLY)
  add_subdirectory(scenes)
  add_subdirectory(generators)
  add_subdirectory(metrics)
  add_subdirectory(models)
  add_subdirectory(reports)
  add_subdirectory(harness)
endif()

if(GIST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GIST_BUILD_BENCHMARKS AND NOT GIST_CORE_ONLY)
  add_subdirectory(benchmarks)
endif()
# The fuzz targets (GIST_FUZZ) and, in every build with tests, their replay of
# fuzz/corpus and fuzz/crashes as unit tests.
if((GIST_FUZZ OR GIST_BUILD_TESTS) AND NOT GIST_CORE_ONLY)
  add_subdirectory(fuzz)
endif()

add_custom_target(format
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/format.sh
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "clang-format every C++ file in place")
