include(GoogleTest)
include(GistTestSuites)

# One ctest test per GoogleTest case (the default), or per suite (scripts/test.sh:
# one process per suite, see cmake/GistTestSuites.cmake).
option(GIST_TEST_PER_SUITE "Register one ctest test per GoogleTest suite instead of per case" OFF)

# Every unit test binary, so a build can ask for just these (scripts/test.sh's
# ASan step): `cmake --build <dir> --target gist_unit_tests`.
add_custom_target(gist_unit_tests)

# One test binary per module folder, mirroring the source tree.
function(gist_test_binary name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gist_target_options(${name})
  if(GIST_UNITY_TESTS)
    gist_unity(${name})
  endif()
  if(GIST_PRECOMPILE_HEADERS)
    target_precompile_headers(${name} PRIVATE <gtest/gtest.h>)
  endif()
  if(GIST_TEST_PER_SUITE)
    gist_discover_test_suites(${name})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
  add_dependencies(gist_unit_tests ${name})
endfunction()

# Unity builds (GIST_UNITY_BUILD): test files whose file-local fixtures share
# names with another test file's of the same binary.
gist_compile_alone(gist_core/search_route_test.cc gist_core/search_test.cc
                   gist_core/pose_refinement_test.cc gist_core/scan_matching_test.cc
                   generators/depth_renderer_test.cc generators/scene_mesh_test.cc
                   generators/simulated_detector_test.cc generators/simulated_labeler_test.cc
                   generators/trajectory_test.cc
                   metrics/instruction_judge_test.cc metrics/product_metrics_test.cc
                   metrics/zone_metrics_test.cc)
gist_test_binary(gist_core_tests gist_core gist_core opencv_ximgproc)
if(NOT GIST_CORE_ONLY)
  gist_test_binary(scenes_tests scenes gist_scenes)
  gist_test_binary(generators_tests generators gist_generators opencv_ximgproc)
  if(TARGET gist_metrics)
    gist_test_binary(metrics_tests metrics gist_metrics gist_generators)
  endif()
  gist_test_binary(models_tests models gist_models Threads::Threads)
  gist_test_binary(harness_tests harness gist_harness)
  # gist serve's handlers and the bench/sweep code are the harness's own
  # (harness/src/web_app.h, bench/, sweep/).
  target_include_directories(harness_tests PRIVATE ${PROJECT_SOURCE_DIR}/harness/src)
  add_subdirectory(integration)
endif()
