# Google Benchmark binaries, one per module folder (all *_benchmark.cc in it).
file(GLOB GIST_GENERATOR_BENCHMARKS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/generators/*_benchmark.cc)
add_executable(generators_benchmark ${GIST_GENERATOR_BENCHMARKS})
target_link_libraries(generators_benchmark PRIVATE gist_generators benchmark::benchmark_main)
target_include_directories(generators_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
gist_target_options(generators_benchmark)
