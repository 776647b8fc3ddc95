# gist_core: the library that runs on a real phone scan. It sees only its own
# include root and links only Eigen, OpenCV and nlohmann-json; this file also
# works as a project of its own (cmake -S gist_core), which the
# core_builds_alone test does to prove it.
cmake_minimum_required(VERSION 3.25)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  project(gist_core LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 23)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio dnn)
  find_package(nlohmann_json 3.10 REQUIRED)
endif()
# Pose refinement's scan matcher and pose graph (Cartographer's solver).
find_package(Ceres 2.1 REQUIRED)

file(GLOB_RECURSE GIST_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(gist_core STATIC ${GIST_CORE_SOURCES})
target_include_directories(gist_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(gist_core PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs
                                       opencv_videoio opencv_dnn
                                       nlohmann_json::nlohmann_json)
target_link_libraries(gist_core PRIVATE Ceres::ceres)
if(COMMAND gist_target_options)
  gist_target_options(gist_core)
else()
  target_compile_options(gist_core PRIVATE -Wall -Wextra -Wpedantic -Werror)
endif()
# rgb.mp4 captures are decoded with OpenCV's videoio (ffmpeg backend on Debian).
target_compile_definitions(gist_core PRIVATE GIST_CORE_HAS_VIDEOIO=1)
# Where the ontology and other shipped knowledge live (gist_core/data). Only
# the file that reads it gets the (absolute, checkout-specific) path, so that
# every other object's command line is the same in any checkout and ccache
# shares them between worktrees.
set_source_files_properties(src/semantic/ontology.cc PROPERTIES
  COMPILE_DEFINITIONS GIST_CORE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# Their file-local helpers share names with other sources' (unity builds).
set_source_files_properties(src/map/pose_refinement.cc src/map/scan_matching.cc
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
