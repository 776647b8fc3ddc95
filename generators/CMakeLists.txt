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
