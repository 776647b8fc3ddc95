# Google Benchmark binaries, one per module folder.
add_executable(generators_benchmark generators/store_generator_benchmark.cc)
target_link_libraries(generators_benchmark PRIVATE gist_generators benchmark::benchmark)
gist_target_options(generators_benchmark)
