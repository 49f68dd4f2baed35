# libFuzzer targets: a separate, small clang build of just the
# readers they exercise, so the main build and CI time are unaffected.
#   CXX=clang++ cmake -S tests/fuzz -B build-fuzz && cmake --build build-fuzz
# tests/run_fuzz.sh does this and runs each target.
cmake_minimum_required(VERSION 3.25)
project(testbed_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with CXX=clang++ (Debian's clang, libclang-rt-14-dev)")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
find_package(OpenEXR 3 CONFIG REQUIRED)
find_package(PNG REQUIRED)

set(sanitize -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
# Our readers, instrumented for coverage and the sanitizers.
add_library(fuzz_readers STATIC ${root}/core/input/parser.cpp ${root}/core/input/cloud.cpp ${root}/core/input/input_file.cpp ${root}/core/input/image_io.cpp)
target_include_directories(fuzz_readers PUBLIC ${root})
target_compile_options(fuzz_readers PUBLIC -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_link_libraries(fuzz_readers PUBLIC OpenEXR::OpenEXR PNG::PNG)
foreach(t fuzz_scene fuzz_cloud fuzz_exr)
  add_executable(${t} ${t}.cpp)
  target_compile_options(${t} PRIVATE ${sanitize})
  target_link_options(${t} PRIVATE ${sanitize})
  target_link_libraries(${t} PRIVATE fuzz_readers)
endforeach()

# The experiment config reader validates labels against the integrator
# registry, so its target takes the whole core and every integrator; toml++
# is compiled header-only here, so that its parser is instrumented too.
find_package(embree 3 CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(flann CONFIG QUIET)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(LZ4 QUIET IMPORTED_TARGET liblz4)
endif()
# The readers come from fuzz_readers, compiled once with the same options (the
# toml++ definitions below reach no reader: none includes toml++).
file(GLOB_RECURSE engine_sources ${root}/core/*.cpp ${root}/integrators/*.cpp)
get_target_property(reader_sources fuzz_readers SOURCES)
list(LENGTH engine_sources n_before)
list(REMOVE_ITEM engine_sources ${reader_sources})
list(LENGTH engine_sources n_after)
math(EXPR n_removed "${n_before} - ${n_after}")
list(LENGTH reader_sources n_readers)
if(NOT n_removed EQUAL n_readers)
  message(FATAL_ERROR "fuzz_engine: ${n_removed} of the ${n_readers} reader sources found in core/")
endif()
add_library(fuzz_engine STATIC ${engine_sources} ${root}/experiments/experiment_config.cpp ${root}/experiments/limits.cpp)
target_include_directories(fuzz_engine PUBLIC ${root})
target_compile_definitions(fuzz_engine PRIVATE TOML_HEADER_ONLY=1 TOML_EXCEPTIONS=1)
target_compile_options(fuzz_engine PUBLIC -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_link_libraries(fuzz_engine PUBLIC fuzz_readers embree TBB::tbb OpenEXR::OpenEXR PNG::PNG)
if(TARGET flann::flann_cpp)
  target_link_libraries(fuzz_engine PUBLIC flann::flann_cpp)
endif()
if(TARGET PkgConfig::LZ4)
  target_link_libraries(fuzz_engine PUBLIC PkgConfig::LZ4)
endif()
add_executable(fuzz_config fuzz_config.cpp)
target_compile_options(fuzz_config PRIVATE ${sanitize})
target_link_options(fuzz_config PRIVATE ${sanitize})
target_link_libraries(fuzz_config PRIVATE fuzz_engine)

# Seed-corpus writer for fuzz_exr (not instrumented: it only writes files).
add_executable(make_exr_seeds make_exr_seeds.cpp)
target_link_libraries(make_exr_seeds PRIVATE OpenEXR::OpenEXR)
