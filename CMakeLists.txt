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

# core/: what every integrator shares, one folder per seam.
add_library(testbed_core STATIC
  # util/ (math, counters) and sampling/ (rng, sampling routines, samplers by dimension)
  core/sampling/sampling.cpp core/sampling/sampler.cpp
  # scene/: the scene and its Embree queries, camera, BSDF, media
  core/scene/scene.cpp core/scene/camera.cpp core/scene/bsdf.cpp core/scene/medium.cpp
  # input/: every file that enters, through one gate; images out
  core/input/parser.cpp core/input/cloud.cpp core/input/input_file.cpp core/input/memory_budget.cpp
  core/input/image_io.cpp
  # lights/: light selection for next-event estimation, the emission distribution (by power or image)
  core/lights/light_sampler.cpp core/lights/light_cache.cpp core/lights/emission.cpp core/lights/image_emission.cpp
  # render/: the integrator interface, its parameters, the driver and the film
  core/render/render.cpp core/render/film.cpp core/render/params.cpp
  # photon_map/: range search over photons (FLANN; nanoflann and a hashed grid for comparison)
  core/photon_map/photon_map.cpp core/photon_map/photon_map_nanoflann.cpp core/photon_map/photon_map_grid.cpp)
# The Sobol block vectorises its concentric map only if the compiler may
# evaluate both arms of a select: no trapping math there. It changes no IEEE
# result, only which transformations are allowed.
set_source_files_properties(core/sampling/sampler.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
target_include_directories(testbed_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(testbed_core PUBLIC TESTBED_SCENE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenes")
target_link_libraries(testbed_core PUBLIC embree TBB::tbb OpenEXR::OpenEXR PNG::PNG)
# FLANN (and lz4, which its index classes reference) stays private to core/photon_map/.
target_link_libraries(testbed_core PRIVATE flann::flann_cpp PkgConfig::LZ4 nanoflann::nanoflann)

# integrators/: the algorithms, by family, over core/; registry.cpp is the one table.
add_library(testbed_integrators STATIC
  integrators/registry.cpp
  integrators/path/pt.cpp integrators/path/ptmis.cpp
  integrators/bidirectional/subpath.cpp integrators/bidirectional/emission_mis.cpp
  integrators/bidirectional/variance_mis.cpp integrators/bidirectional/bdpt.cpp integrators/bidirectional/lt.cpp
  integrators/bidirectional/vcm_mis.cpp integrators/bidirectional/vcm.cpp integrators/bidirectional/merge_choice.cpp
  integrators/photon/photon_tracer.cpp integrators/photon/photon_mapper.cpp
  integrators/photon/pm.cpp integrators/photon/ppm.cpp integrators/photon/vpm.cpp
  integrators/mcmc/primary_samples.cpp integrators/mcmc/metropolis.cpp integrators/mcmc/pssmlt.cpp integrators/mcmc/mmlt.cpp)
target_link_libraries(testbed_integrators PUBLIC testbed_core)

# Integrators compiled in from folders outside the tree (integrators/README.md):
# every .cpp there joins each program that links the integrators (the CLI,
# the tests, the benchmarks) as an object file, so that its
# RegisterIntegrator object runs before main and the registry lists it.
set(TESTBED_EXTRA_INTEGRATORS "" CACHE STRING "folders of extra integrators (;-separated) to compile in and register")
set(extra_integrator_sources "")
foreach(dir IN LISTS TESTBED_EXTRA_INTEGRATORS)
  file(GLOB found CONFIGURE_DEPENDS "${dir}/*.cpp")
  if(NOT found)
    message(FATAL_ERROR "TESTBED_EXTRA_INTEGRATORS: no .cpp file in '${dir}'")
  endif()
  list(APPEND extra_integrator_sources ${found})
endforeach()
if(extra_integrator_sources)
  add_library(testbed_extra_integrators OBJECT ${extra_integrator_sources})
  target_link_libraries(testbed_extra_integrators PUBLIC testbed_core)
  target_include_directories(testbed_extra_integrators PRIVATE ${TESTBED_EXTRA_INTEGRATORS})
  target_sources(testbed_integrators INTERFACE $<TARGET_OBJECTS:testbed_extra_integrators>)
  message(STATUS "extra integrators: ${extra_integrator_sources}")
endif()

# experiments/: jobs, the CLI, benchmarks.
add_library(testbed_jobs STATIC experiments/job.cpp experiments/limits.cpp experiments/pixel_classes.cpp experiments/repeat_stats.cpp experiments/experiment_config.cpp experiments/harness.cpp experiments/harness_plan.cpp experiments/harness_references.cpp experiments/harness_metrics.cpp)
target_compile_definitions(testbed_jobs PRIVATE TESTBED_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(testbed_jobs PUBLIC testbed_integrators PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)

add_executable(testbed experiments/testbed.cpp)
target_link_libraries(testbed PRIVATE testbed_jobs CLI11::CLI11)

add_executable(testbed_bench experiments/bench/bench_main.cpp)
target_link_libraries(testbed_bench PRIVATE testbed_integrators benchmark::benchmark)

enable_testing()
add_subdirectory(tests)

# The Python module `testbed` (experiments/python/): thin bindings over runJob,
# the registry, the harness and the EXR reader, built for Debian's python3 (the
# one with numpy; another python3 may come first on PATH). Its libraries are
# the CLI's, compiled position-independent so a shared module can hold them;
# -fno-semantic-interposition keeps the inlining that PIE code gets.
set(Python3_EXECUTABLE /usr/bin/python3)
find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
set_target_properties(testbed_core testbed_integrators testbed_jobs PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(TARGET testbed_extra_integrators)
  set_target_properties(testbed_extra_integrators PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
target_compile_options(testbed_core PUBLIC -fno-semantic-interposition)
# NO_EXTRAS: no link-time optimisation of the one binding file (it gains nothing
# there and GCC warns that it runs its LTO jobs serially).
pybind11_add_module(testbed_python NO_EXTRAS experiments/python/module.cpp)
target_link_libraries(testbed_python PRIVATE testbed_jobs)
set_target_properties(testbed_python PROPERTIES OUTPUT_NAME testbed LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
