# libFuzzer targets, one per reader or parser of outside input: <name>_fuzz.cc
# defines LLVMFuzzerTestOneInput and calls the project's real entry point.
#
# GIST_FUZZ (Clang): <name>_fuzz links libFuzzer's main, the whole build
# instrumented for coverage under ASan + UBSan; scripts/fuzz.sh runs them.
# Every build with tests: <name>_fuzz_replay links replay_main.cc instead and
# is the unit test fuzz.<name>, which replays fuzz/corpus/<name>/ and every
# crash found so far in fuzz/crashes/<name>/ (part of gist_unit_tests, so the
# CI's ASan + UBSan step runs it).
add_library(gist_fuzz_support STATIC fuzz_support.cc)
target_link_libraries(gist_fuzz_support PUBLIC gist_core)
gist_target_options(gist_fuzz_support)
if(GIST_BUILD_TESTS)
  add_library(gist_fuzz_replay_main OBJECT replay_main.cc)
  target_link_libraries(gist_fuzz_replay_main PRIVATE gist_fuzz_support)
  gist_target_options(gist_fuzz_replay_main)
endif()

function(gist_fuzz_target name)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cc)
  if(GIST_FUZZ)
    add_executable(${name}_fuzz ${source})
    target_link_libraries(${name}_fuzz PRIVATE gist_fuzz_support ${ARGN})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    gist_target_options(${name}_fuzz)
    add_dependencies(gist_fuzz_targets ${name}_fuzz)
  endif()
  if(GIST_BUILD_TESTS)
    add_executable(${name}_fuzz_replay ${source} $<TARGET_OBJECTS:gist_fuzz_replay_main>)
    target_link_libraries(${name}_fuzz_replay PRIVATE gist_fuzz_support ${ARGN})
    gist_target_options(${name}_fuzz_replay)
    add_test(NAME fuzz.${name}
             COMMAND ${name}_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS unit TIMEOUT 120)
    add_dependencies(gist_unit_tests ${name}_fuzz_replay)
  endif()
endfunction()

add_custom_target(gist_fuzz_targets)
gist_fuzz_target(odometry_csv)
gist_fuzz_target(camera_matrix_csv)
gist_fuzz_target(capture_folder)
gist_fuzz_target(scene_json gist_scenes)
gist_fuzz_target(store_spec_json gist_generators)
gist_fuzz_target(map_bundle)
gist_fuzz_target(posemap)
gist_fuzz_target(search_query)
gist_fuzz_target(instruction gist_metrics)
gist_fuzz_target(web_app gist_harness)
# web_app.h is the harness's own header (harness/src).
foreach(t web_app_fuzz web_app_fuzz_replay)
  if(TARGET ${t})
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/harness/src)
  endif()
endforeach()
