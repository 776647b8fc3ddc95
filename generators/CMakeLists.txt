# The simulator: store generator, catalogue, trajectories, renderer (Embree
# depth, OSMesa colour) and simulated sensors. Reads ground truth; may use
# gist_core types.
file(GLOB GIST_GENERATOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(gist_generators STATIC ${GIST_GENERATOR_SOURCES})
target_include_directories(gist_generators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gist_generators PUBLIC gist_core gist_scenes Threads::Threads
                                      PRIVATE embree assimp::assimp PkgConfig::OSMesa)
gist_target_options(gist_generators)
# Unity builds (GIST_UNITY_BUILD): these define file-local helpers (Num,
# Blend, Options, CheckRange, FixtureColor, ...) under names other sources here use.
gist_compile_alone(src/depth_renderer.cc src/simulated_labeler.cc src/simulated_navcomposer.cc
                   src/store_figure.cc src/store_generator.cc src/store_layout.cc src/store_spec.cc)
