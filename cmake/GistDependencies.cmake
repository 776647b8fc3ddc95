# Finds the design-card packages, all from Debian 12 (scripts/install-deps.sh).
include_guard(GLOBAL)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(nlohmann_json 3.10 REQUIRED)

if(NOT GIST_CORE_ONLY)
  find_package(embree 3 REQUIRED)
  find_package(assimp REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(Threads REQUIRED)
  # models/: the OpenAI-compatible client (libcurl4-openssl-dev).
  find_package(CURL REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OSMesa REQUIRED IMPORTED_TARGET osmesa)
endif()

if(GIST_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
# OpenCV's contrib thinning is the reference our own Zhang–Suen is checked and
# timed against; only tests and benchmarks link it, never gist_core.
if(GIST_BUILD_TESTS OR GIST_BUILD_BENCHMARKS)
  find_package(OpenCV 4 REQUIRED COMPONENTS ximgproc)
endif()
if(GIST_BUILD_BENCHMARKS AND NOT GIST_CORE_ONLY)
  find_package(benchmark REQUIRED)
endif()
