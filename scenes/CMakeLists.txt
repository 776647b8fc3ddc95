# The scene contract (C++ types for scene.json, the catalogue and ground truth)
# and the world's data (presets, catalogue sources, scenarios), embedded.
include(GistEmbed)
file(GLOB_RECURSE GIST_SCENE_DATA CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/*.json
     ${CMAKE_CURRENT_SOURCE_DIR}/data/*.obj)
list(SORT GIST_SCENE_DATA)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${GIST_SCENE_DATA})
gist_embed_files(${CMAKE_CURRENT_BINARY_DIR}/embedded_data.cc gist::scenes
                 ${CMAKE_CURRENT_SOURCE_DIR}/data ${GIST_SCENE_DATA})

add_library(gist_scenes STATIC src/scene.cc src/catalogue.cc src/queries.cc ${CMAKE_CURRENT_BINARY_DIR}/embedded_data.cc)
target_include_directories(gist_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(gist_scenes PUBLIC gist_core)
gist_target_options(gist_scenes)
