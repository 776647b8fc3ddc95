# models/: the real model back ends behind gist_core's interfaces (and the
# metrics judge): an OpenAI-compatible chat-completions client over libcurl
# with a response cache, and the labeller, zone assigner, search intent,
# instruction writer and judge built on it. gist_core stays free of HTTP; the
# harness links this library and switches each interface with a flag.
file(GLOB_RECURSE GIST_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(gist_models STATIC ${GIST_MODELS_SOURCES})
target_include_directories(gist_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(gist_models PUBLIC gist_core gist_scenes gist_metrics PRIVATE CURL::libcurl Threads::Threads)
gist_target_options(gist_models)
