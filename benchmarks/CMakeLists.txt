# Google Benchmark binaries, one per module folder (all *_benchmark.cc in it).
function(gist_benchmark_binary name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_benchmark.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  gist_target_options(${name})
endfunction()

# Core benchmarks may generate their inputs (a store's map, a rendered
# capture) with the simulator; the code they time is gist_core's alone.
gist_benchmark_binary(gist_core_benchmark gist_core gist_core gist_generators opencv_ximgproc)
gist_benchmark_binary(generators_benchmark generators gist_generators)
# Instruction judge and follower on a generated store (the store is the
# simulator's; the code timed is metrics').
gist_benchmark_binary(metrics_benchmark metrics gist_metrics gist_generators)
