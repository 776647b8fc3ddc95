# reports/: figures and tables a person reads (map figures now; the bench
# report later). Draws gist_core types; never reads ground truth itself.
file(GLOB_RECURSE GIST_REPORTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(gist_reports STATIC ${GIST_REPORTS_SOURCES})
target_include_directories(gist_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(gist_reports PUBLIC gist_core opencv_imgproc)
gist_target_options(gist_reports)
gist_compile_alone(src/map_figures.cc src/zone_figure.cc)  # unity builds: each has its own Canvas
