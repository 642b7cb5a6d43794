cmake_minimum_required(VERSION 3.20)
project(lumitex VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# The binary is build/lumitex, where the README and scripts expect it.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Link-time optimisation lets the bake loop inline texture sampling and shading
# across files (measured in docs/BENCHMARKS.md).
include(CheckIPOSupported)
check_ipo_supported(RESULT LUMITEX_IPO OUTPUT _ipo_msg LANGUAGES CXX)
if(LUMITEX_IPO AND CMAKE_BUILD_TYPE STREQUAL "Release")
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
endif()

option(LUMITEX_TESTS "Build the test suite" ON)
option(LUMITEX_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LUMITEX_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(LUMITEX_SANITIZE OR LUMITEX_FUZZ)
  # Sanitizers (and the fuzzers, which include them) instrument every file of ours.
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(LUMITEX_SANITIZED=1)
  if(LUMITEX_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
    # The convention libpng and libspng fuzz under: checksums a mutated input
    # cannot fix up are not enforced, so the fuzzer reaches what lies behind them.
    add_compile_definitions(FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION=1)
  endif()
endif()
option(LUMITEX_BENCH "Build the benchmark tools" ON)

# Every dependency comes from Debian's packages (scripts/setup.sh installs them).
find_package(glm REQUIRED)
find_package(TBB REQUIRED)
# OpenImageIO through pkg-config: Debian's CMake package for it names OpenCV's
# headers and the command-line tools as required, which lumitex needs neither of.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET spng)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
find_package(draco REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(tsl-robin-map REQUIRED)

set(LUMITEX_WARNINGS -Wall -Wextra -Wno-unused-parameter)

# The engine: plain types and algorithms, no file format.
add_library(lumitex_engine STATIC
  exporter/charts.cpp
  exporter/density.cpp
  exporter/pack.cpp
  exporter/shading.cpp
  exporter/texture.cpp
  exporter/texture_release.cpp
  exporter/tonemap.cpp
  exporter/falsecolor.cpp
  exporter/gutter.cpp
  exporter/groups.cpp
  exporter/bake.cpp
  exporter/pipeline.cpp
  exporter/scene.cpp
  exporter/stats.cpp
  exporter/measure.cpp
  exporter/simplify.cpp)
target_include_directories(lumitex_engine PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(lumitex_engine PUBLIC glm::glm TBB::tbb PRIVATE meshoptimizer::meshoptimizer tsl::robin_map)
target_compile_options(lumitex_engine PRIVATE ${LUMITEX_WARNINGS})

# Readers and writers. tinygltf is compiled here (one translation unit) rather
# than linked from Debian's libtinygltf.so, because that build has no Draco.
add_library(lumitex_formats STATIC
  formats/tinygltf_impl.cpp
  formats/gltf_reader.cpp
  formats/gltf_prescan.cpp
  formats/image_io.cpp
  formats/png_codec.cpp
  formats/deflate.cpp
  formats/jpeg_codec.cpp
  formats/report_json.cpp
  formats/false_color_table.cpp
  formats/output_dir.cpp
  formats/export_job.cpp
  formats/glb_builder.cpp
  formats/draco_codec.cpp
  formats/writer_common.cpp
  formats/gltf_writer.cpp
  formats/vrml_writer.cpp
  formats/baseline_writer.cpp
  formats/lightmap_scene_writer.cpp
  formats/tonemap_job.cpp
  formats/vrml_reader.cpp
  formats/measure_job.cpp)
target_include_directories(lumitex_formats PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(lumitex_formats SYSTEM PRIVATE /usr/include/stb)
target_link_libraries(lumitex_formats PUBLIC lumitex_engine
  PRIVATE PkgConfig::DEFLATE PkgConfig::SPNG PkgConfig::TURBOJPEG draco::draco nlohmann_json::nlohmann_json ZLIB::ZLIB ${CMAKE_DL_LIBS})
target_compile_options(lumitex_formats PRIVATE ${LUMITEX_WARNINGS})
# OpenImageIO, in a module the formats library loads on first use
# (formats/oiio_module.h): a process that reads no image and writes PNG only
# never loads its ~250 libraries. Built beside the executables, where
# image_io.cpp looks for it.
add_library(lumitex_oiio MODULE formats/oiio_module.cpp)
target_include_directories(lumitex_oiio PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(lumitex_oiio PRIVATE PkgConfig::OIIO)
set_target_properties(lumitex_oiio PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_compile_options(lumitex_oiio PRIVATE ${LUMITEX_WARNINGS})
add_dependencies(lumitex_formats lumitex_oiio)
set_source_files_properties(formats/tinygltf_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")

# libextern_draco.so: the Draco decoding interface Blender's glTF importer
# loads with ctypes (Debian's Blender ships without one). Only the importer's
# functions are exported; scripts/blender/render.py points
# BLENDER_EXTERN_DRACO_LIBRARY_PATH at the built file.
add_library(extern_draco SHARED formats/extern_draco.cpp)
target_link_libraries(extern_draco PRIVATE draco::draco)
set_target_properties(extern_draco PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_options(extern_draco PRIVATE ${LUMITEX_WARNINGS})

# The thin CLI: options (a library, so tests parse command lines too) and main.
add_library(lumitex_cli STATIC cli/options.cpp cli/malloc_policy.cpp)
target_link_libraries(lumitex_cli PUBLIC lumitex_engine)
target_compile_options(lumitex_cli PRIVATE ${LUMITEX_WARNINGS})
add_executable(lumitex cli/main.cpp)
target_link_libraries(lumitex PRIVATE lumitex_cli lumitex_formats)
target_compile_options(lumitex PRIVATE ${LUMITEX_WARNINGS})

# The Blender add-on (File > Export > lumitex): one zip with the bake scripts
# and the binary (scripts/blender/build_addon.py; docs/BLENDER.md).
set(LUMITEX_ADDON_SOURCES scripts/blender/addon/__init__.py scripts/blender/addon/blender_manifest.toml
    scripts/blender/export_scene.py scripts/blender/imap.py scripts/blender/map_filter.py
    scripts/blender/lumitex_blender.py scripts/blender/build_addon.py)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/lumitex_blender_addon.zip
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/blender/build_addon.py
          ${CMAKE_BINARY_DIR}/lumitex_blender_addon.zip --lumitex $<TARGET_FILE:lumitex>
  DEPENDS lumitex lumitex_oiio ${LUMITEX_ADDON_SOURCES}
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} VERBATIM)
add_custom_target(blender_addon ALL DEPENDS ${CMAKE_BINARY_DIR}/lumitex_blender_addon.zip)

if(LUMITEX_BENCH)
  add_executable(lumitex_bench scripts/bench/bench_bake.cpp)
  target_link_libraries(lumitex_bench PRIVATE lumitex_cli lumitex_formats ZLIB::ZLIB)
endif()

if(LUMITEX_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# libFuzzer targets (clang): cmake -DLUMITEX_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh).
if(LUMITEX_FUZZ)
  foreach(target fuzz_gltf_reader fuzz_export fuzz_draco fuzz_vrml_reader fuzz_png fuzz_deflate)
    add_executable(${target} tests/fuzz/${target}.cpp)
    target_link_libraries(${target} PRIVATE lumitex_formats)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
  add_executable(fuzz_make_draco_seeds tests/fuzz/make_draco_seeds.cpp)
  target_link_libraries(fuzz_make_draco_seeds PRIVATE draco::draco)
endif()
