cmake_minimum_required(VERSION 3.18)
project(adrrs_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# Embree is not linked: embree_adapter.cpp loads it at run time (see the comment there), so only libdl.
option(ADRRS_KEEP_SYMBOLS "keep symbols in the module (for profilers)" OFF)
if(ADRRS_KEEP_SYMBOLS)
  set(ADRRS_STRIP NOSTRIP)
endif()
nanobind_add_module(_core NB_STATIC ${ADRRS_STRIP}
  src/bindings.cpp
  src/python/scene_v.cpp
  src/python/camera_settings_v.cpp
  src/python/session_v.cpp
  src/python/testing_v.cpp
  src/bsdf.cpp
  src/camera.cpp
  src/embree_adapter.cpp
  src/environment.cpp
  src/film.cpp
  src/guiding_field.cpp
  src/lamp.cpp
  src/texture.cpp
  src/path_tracer.cpp
  src/image_statistics.cpp
  src/pixel_estimate.cpp
  src/radiance_cache.cpp
  src/ray_benchmark.cpp
  src/render_session.cpp
  src/scene.cpp
  src/noise.cpp
  src/voronoi.cpp
  src/shader_graph.cpp)
# AddressSanitizer + UndefinedBehaviorSanitizer build for `build.py test --sanitize` (never shipped).
option(ADRRS_SANITIZE "build with -fsanitize=address,undefined" OFF)
if(ADRRS_SANITIZE)
  target_compile_options(_core PRIVATE -Wall -Wextra -O1 -g1 -fno-omit-frame-pointer
                         -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  target_link_options(_core PRIVATE -fsanitize=address,undefined)
  target_compile_definitions(_core PRIVATE ADRRS_SANITIZE=1)
else()
  target_compile_options(_core PRIVATE -Wall -Wextra -O3)
endif()
target_link_libraries(_core PRIVATE ${CMAKE_DL_LIBS} pthread)

install(TARGETS _core LIBRARY DESTINATION adrrs_core)
