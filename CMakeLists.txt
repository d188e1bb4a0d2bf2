cmake_minimum_required(VERSION 3.22)
project(mocart VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# A program loads only the shared libraries it uses: the tools share one static library (mocart_tools) whose plots
# need OpenCV's image codecs (and with them ~130 more libraries: GDCM, codecs, ...), which a tool that draws no plot
# would otherwise load and relocate at every start (0.1 s of mocart-offline's 1.7 s on a 6-lap session).
add_link_options(LINKER:--as-needed)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(MOCART_WERROR "Treat warnings as errors" OFF)
option(MOCART_BUILD_TESTS "Build the tests" ON)
option(MOCART_BUILD_BENCH "Build the benchmarks" ON)
option(MOCART_BUILD_FUZZ "Build the libFuzzer targets (clang; preset fuzz, docs/fuzzing.md)" OFF)

# Warnings for our own targets (not for generated LCM code, which is header-only and included as SYSTEM).
add_library(mocart_warnings INTERFACE)
target_compile_options(mocart_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(MOCART_WERROR)
  target_compile_options(mocart_warnings INTERFACE -Werror)
endif()

# LCM comes from the project venv (scripts/setup.sh): its wheel carries the CMake package config.
set(MOCART_VENV "${CMAKE_SOURCE_DIR}/.venv" CACHE PATH "Project-local Python venv holding the pinned lcm wheel")
file(GLOB _lcm_cfg_dirs "${MOCART_VENV}/lib/python3*/site-packages/lib/lcm/cmake")
find_package(lcm 1.5.3 REQUIRED CONFIG HINTS ${_lcm_cfg_dirs})
include(${LCM_USE_FILE})
get_filename_component(MOCART_LCM_PREFIX "${lcm_DIR}/../../.." ABSOLUTE)
set(MOCART_LCM_JAR "${MOCART_LCM_PREFIX}/share/java/lcm.jar")
set(MOCART_LCM_BIN "${MOCART_VENV}/bin")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
# OpenCV: only core, imgproc and imgcodecs are needed (plots). Debian's per-module -dev packages carry no CMake
# config (that comes with the heavy libopencv-dev meta-package), so import the three libraries directly.
find_path(MOCART_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(mocart_opencv INTERFACE)
foreach(_m core imgproc imgcodecs)
  find_library(MOCART_OPENCV_${_m} opencv_${_m} REQUIRED)
  target_link_libraries(mocart_opencv INTERFACE ${MOCART_OPENCV_${_m}})
endforeach()
target_include_directories(mocart_opencv SYSTEM INTERFACE ${MOCART_OPENCV_INCLUDE})
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# Log chunks (files/log_chunk.hpp): LZ4 packs them, zlib's CRC-32 checks them (Debian's liblz4-dev, zlib1g-dev).
find_package(ZLIB REQUIRED)
find_path(MOCART_LZ4_INCLUDE lz4.h REQUIRED)
find_library(MOCART_LZ4_LIB lz4 REQUIRED)
add_library(mocart_lz4 INTERFACE)
target_link_libraries(mocart_lz4 INTERFACE ${MOCART_LZ4_LIB})
target_include_directories(mocart_lz4 SYSTEM INTERFACE ${MOCART_LZ4_INCLUDE})

# ezc3d (C3D files) from the venv's wheel. Its own CMake config points at the wrong include folder, so import
# the library directly: headers in <venv>/include/ezc3d, the library in site-packages/ezc3d/.
file(GLOB _ezc3d_libs "${MOCART_VENV}/lib/python3*/site-packages/ezc3d/libezc3d.so")
find_path(MOCART_EZC3D_INCLUDE ezc3d/ezc3d.h HINTS "${MOCART_VENV}/include" NO_DEFAULT_PATH REQUIRED)
if(NOT _ezc3d_libs)
  message(FATAL_ERROR "ezc3d not found in ${MOCART_VENV} (run scripts/setup.sh)")
endif()
list(GET _ezc3d_libs 0 MOCART_EZC3D_LIB)
add_library(mocart_ezc3d SHARED IMPORTED)
set_target_properties(mocart_ezc3d PROPERTIES IMPORTED_LOCATION "${MOCART_EZC3D_LIB}")
target_include_directories(mocart_ezc3d SYSTEM INTERFACE "${MOCART_EZC3D_INCLUDE}" "${MOCART_EZC3D_INCLUDE}/ezc3d")
find_package(Java COMPONENTS Development)

# The seam check: the build fails if a pure library's folder includes the bus, logging, files, clocks or the OS.
function(mocart_seam_check target dir)
  add_custom_target(${target}_seam ALL
    COMMAND ${CMAKE_COMMAND} -DCORE_DIR=${dir} -P ${CMAKE_SOURCE_DIR}/cmake/CheckCoreSeam.cmake
    COMMENT "Checking that ${target} uses only Eigen and the standard library")
  add_dependencies(${target} ${target}_seam)
endfunction()

# A process or tool main only parses its command line and calls its library: compiled without optimisation. At -O2
# CLI11's inline code made each main cost 15-20 s of the build; no result changes (the work is in the libraries,
# and without -ffast-math or FMA the optimisation level does not change a floating-point result).
function(mocart_thin_mains)
  get_property(_targets DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(_t ${_targets})
    get_target_property(_type ${_t} TYPE)
    if(_type STREQUAL "EXECUTABLE")
      target_compile_options(${_t} PRIVATE -O0)
    endif()
  endforeach()
endfunction()

add_subdirectory(lcmtypes)
add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(analysis)
add_subdirectory(files)
add_subdirectory(bus)
add_subdirectory(drivers)
add_subdirectory(io)
add_subdirectory(reporting)
add_subdirectory(estimator)
add_subdirectory(logger)
add_subdirectory(tools)
if(MOCART_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(MOCART_BUILD_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(MOCART_BUILD_BENCH)
  add_subdirectory(bench)
endif()
