cmake_minimum_required(VERSION 3.25)
project(testbed LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# Debian 12 packages only (see README): nothing is downloaded, nothing vendored.
find_package(embree 3 CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(OpenEXR 3 CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
# FLANN (header-only C++ API) for the photon maps; its index classes need lz4 at link time.
find_package(flann CONFIG REQUIRED)
# nanoflann (header only): the photon maps' comparison structure.
find_package(nanoflann CONFIG REQUIRED)
find_package(GTest CONFIG REQUIRED)
find_package(benchmark CONFIG REQUIRED)

# core/: the scene core every integrator shares.
add_library(testbed_core STATIC
  core/bsdf.cpp core/camera.cpp core/film.cpp core/image_io.cpp core/params.cpp
  core/parser.cpp core/render.cpp core/sampling.cpp core/scene.cpp core/subpath.cpp
  core/photon_map.cpp core/photon_map_nanoflann.cpp core/photon_tracer.cpp
  core/light_sampler.cpp core/light_emission.cpp core/light_cache.cpp)
# The Sobol block (core/sampler.cpp) vectorises its concentric map only if the
# compiler may evaluate both arms of a select: no trapping math there. It
# changes no IEEE result, only which transformations are allowed.
set_source_files_properties(core/sampler.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
# Directly seen emission in bdpt and lt (issue 12).
target_sources(testbed_core PRIVATE core/emission_mis.cpp)
target_sources(testbed_core PRIVATE core/variance_mis.cpp)
target_sources(testbed_core PRIVATE core/sampler.cpp)
# Participating media (issue 7): density and majorant grids, delta and ratio tracking.
target_sources(testbed_core PRIVATE core/medium.cpp core/volume_photon_tracer.cpp)
# Hostile input (issue 10): the input-file gate, the cloud reader, the memory budget.
target_sources(testbed_core PRIVATE core/input_file.cpp core/cloud.cpp core/memory_budget.cpp)
target_include_directories(testbed_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(testbed_core PUBLIC TESTBED_SCENE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenes")
target_link_libraries(testbed_core PUBLIC embree TBB::tbb OpenEXR::OpenEXR PNG::PNG)
# FLANN (and lz4, which its index classes reference) stays private to core/photon_map.cpp.
target_link_libraries(testbed_core PRIVATE flann::flann_cpp PkgConfig::LZ4 nanoflann::nanoflann)

# integrators/: one file pair each, depending on core/ only.
add_library(testbed_integrators STATIC
  integrators/registry.cpp integrators/pt.cpp integrators/bdpt.cpp integrators/lt.cpp
  integrators/pm.cpp integrators/ppm.cpp)
target_sources(testbed_integrators PRIVATE integrators/vpm.cpp)
target_link_libraries(testbed_integrators PUBLIC testbed_core)

# experiments/: jobs, the CLI, benchmarks.
add_library(testbed_jobs STATIC experiments/job.cpp experiments/pixel_classes.cpp experiments/experiment_config.cpp experiments/harness.cpp)
target_compile_definitions(testbed_jobs PRIVATE TESTBED_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(testbed_jobs PUBLIC testbed_integrators PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)

add_executable(testbed experiments/testbed.cpp)
target_link_libraries(testbed PRIVATE testbed_jobs CLI11::CLI11)

add_executable(testbed_bench experiments/bench/bench_main.cpp)
target_link_libraries(testbed_bench PRIVATE testbed_integrators benchmark::benchmark)

enable_testing()
add_subdirectory(tests)
