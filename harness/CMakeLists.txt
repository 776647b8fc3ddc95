# The `gist` command: subcommands, shared CLI plumbing, (later) bench, sweeps, server.
# Every .cc under src/ but main.cc: one file per subcommand, the bench
# orchestration (src/bench/) and the ground-truth evaluators (src/scoring/).
file(GLOB_RECURSE GIST_HARNESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
list(REMOVE_ITEM GIST_HARNESS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cc)
add_library(gist_harness STATIC ${GIST_HARNESS_SOURCES})
set_source_files_properties(src/bench_command.cc src/sweep_command.cc PROPERTIES COMPILE_DEFINITIONS GIST_VERSION="${PROJECT_VERSION}")
target_include_directories(gist_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gist_harness PUBLIC gist_core gist_generators gist_metrics gist_models gist_reports CLI11::CLI11)
gist_target_options(gist_harness)

add_executable(gist src/main.cc)
target_include_directories(gist PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gist PRIVATE gist_harness)
target_compile_definitions(gist PRIVATE GIST_VERSION="${PROJECT_VERSION}")
set_target_properties(gist PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
gist_target_options(gist)

# gist serve: the page (harness/web/) embedded into the binary. Its HTTP
# server is our own (src/web_server.cc, epoll and a worker pool; README's
# dependency table says why no library): threads only.
find_package(Threads REQUIRED)
set(GIST_WEB_FILES ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html
                   ${CMAKE_CURRENT_SOURCE_DIR}/web/app.js
                   ${CMAKE_CURRENT_SOURCE_DIR}/web/style.css)
set(GIST_WEB_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/gist_web_assets.h)
string(REPLACE ";" "|" GIST_WEB_FILE_LIST "${GIST_WEB_FILES}")
add_custom_command(OUTPUT ${GIST_WEB_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUT=${GIST_WEB_HEADER} "-DFILES=${GIST_WEB_FILE_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedWebAssets.cmake
  DEPENDS ${GIST_WEB_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedWebAssets.cmake
  COMMENT "Embedding the gist serve page" VERBATIM)
target_sources(gist_harness PRIVATE ${GIST_WEB_HEADER})
target_include_directories(gist_harness PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(gist_harness PUBLIC Threads::Threads)
