cmake_minimum_required(VERSION 3.25)
project(cellar VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# -DCELLAR_SANITIZE=address,undefined (or ON, the same): every target, tests included, is built
# with AddressSanitizer and UndefinedBehaviorSanitizer; undefined behaviour stops the program
# (-fno-sanitize-recover), so a test that hits it fails. scripts/test --sanitize builds this into
# build-asan/. Debian's Embree and TBB are not instrumented.
set(CELLAR_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined (or ON)")
if(CELLAR_SANITIZE)
  if(CELLAR_SANITIZE STREQUAL "ON")
    set(CELLAR_SANITIZE "address,undefined")
  endif()
  # -O1: sanitized code compiles several times slower at -O2 and gains little speed from it.
  add_compile_options(-O1 -g1 -fsanitize=${CELLAR_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${CELLAR_SANITIZE})
endif()

# libFuzzer harnesses in fuzz/ (clang only): -DCELLAR_FUZZ=ON with CMAKE_CXX_COMPILER=clang++.
option(CELLAR_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang)" OFF)

# Every dependency is a Debian 12 package; scripts/setup installs them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LMDB REQUIRED IMPORTED_TARGET lmdb)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
find_package(embree 3.13 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Warnings are errors for our own code only (targets below use cellar_warnings).
add_library(cellar_warnings INTERFACE)
target_compile_options(cellar_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wno-missing-field-initializers -Werror)
add_library(cellar_opt INTERFACE)
target_compile_options(cellar_opt INTERFACE $<$<CONFIG:Release>:-O3 -march=x86-64-v2>)

# Include paths are root-relative: #include "engine/env.h".
function(cellar_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE cellar_warnings cellar_opt)
endfunction()

add_subdirectory(base)
add_subdirectory(engine)
add_subdirectory(schema)
add_subdirectory(modeler)
add_subdirectory(accel)
add_subdirectory(tracer)
add_subdirectory(render)
add_subdirectory(audit)
add_subdirectory(cli)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
option(CELLAR_BENCH "Build the benchmark programs in bench/" ON)
if(CELLAR_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(CELLAR_FUZZ)
  add_subdirectory(fuzz)
endif()
