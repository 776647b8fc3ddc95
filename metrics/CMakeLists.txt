# metrics/: scoring of gist_core outputs against ground truth (the only code
# besides the simulated sensors that reads it).
file(GLOB_RECURSE GIST_METRICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
if(GIST_METRICS_SOURCES)
  add_library(gist_metrics STATIC ${GIST_METRICS_SOURCES})
  target_include_directories(gist_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(gist_metrics PUBLIC gist_core gist_scenes)
  gist_target_options(gist_metrics)
  gist_compile_alone(src/product_metrics.cc src/zone_metrics.cc)  # unity builds: own Ratio, Cross, ...
endif()
# The judge's versioned config (judge_v1.json) is found here by default (on
# the one file that reads it: see gist_core/CMakeLists.txt).
set_source_files_properties(src/instruction_judge.cc PROPERTIES
  COMPILE_DEFINITIONS GIST_METRICS_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
