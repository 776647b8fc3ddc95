# The `gist` command: subcommands, shared CLI plumbing, (later) bench, sweeps, server.
add_library(gist_harness STATIC src/cli_context.cc src/generate_command.cc src/render_command.cc
                                src/map_command.cc src/map_scoring.cc src/route_command.cc
                                src/search_command.cc)
# gist bench: the orchestration, its stage cache and results.
target_sources(gist_harness PRIVATE src/bench_command.cc src/bench/stage_cache.cc src/bench/bench_results.cc)
set_source_files_properties(src/bench_command.cc PROPERTIES COMPILE_DEFINITIONS GIST_VERSION="${PROJECT_VERSION}")
target_include_directories(gist_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gist_harness PUBLIC gist_core gist_generators gist_metrics gist_reports CLI11::CLI11)
gist_target_options(gist_harness)

add_executable(gist src/main.cc)
target_include_directories(gist PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gist PRIVATE gist_harness)
target_compile_definitions(gist PRIVATE GIST_VERSION="${PROJECT_VERSION}")
set_target_properties(gist PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
gist_target_options(gist)
