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
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET OpenEXR)
find_package(embree 3.13 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# IFC++ (libifcplusplus-dev) reads IFC4, which Assimp refuses (modeler/ifc_reader.h). Debian ships
# it without pkg-config or CMake files: its header, its library and Carve's, found by name.
find_path(IFCPP_INCLUDE_DIR ifcpp/reader/ReaderSTEP.h)
find_library(IFCPP_LIBRARY IfcPlusPlus PATH_SUFFIXES ifcplusplus)
find_library(CARVE_LIBRARY carve PATH_SUFFIXES ifcplusplus)
if(NOT IFCPP_INCLUDE_DIR OR NOT IFCPP_LIBRARY OR NOT CARVE_LIBRARY)
  message(FATAL_ERROR "IFC++ not found (ifcpp/reader/ReaderSTEP.h: ${IFCPP_INCLUDE_DIR}, "
          "libIfcPlusPlus: ${IFCPP_LIBRARY}, libcarve: ${CARVE_LIBRARY}); install the Debian "
          "package libifcplusplus-dev (scripts/setup does)")
endif()
add_library(IfcPlusPlus::IfcPlusPlus INTERFACE IMPORTED)
set_target_properties(IfcPlusPlus::IfcPlusPlus PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${IFCPP_INCLUDE_DIR}"
  INTERFACE_LINK_LIBRARIES "${IFCPP_LIBRARY};${CARVE_LIBRARY}")

# Warnings are errors for our own code only (targets below use cellar_warnings).
add_library(cellar_warnings INTERFACE)
target_compile_options(cellar_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wno-missing-field-initializers -Werror)
add_library(cellar_opt INTERFACE)
target_compile_options(cellar_opt INTERFACE $<$<CONFIG:Release>:-O3 -march=x86-64-v2>)

# Include paths hold the module boundaries by construction (docs/architecture.md, Modules;
# scripts/check-includes states the same rules and names each breach). Includes are written
# root-relative (#include "engine/env.h"), but no target has the source root on its path: each
# module M gets two folders of links in the build tree,
#   include/public/M/M/<each header listed in M/PUBLIC_HEADERS>   on M's PUBLIC include path,
#   include/private/M/M -> M/                                      on M's PRIVATE include path,
# so code outside M that includes a private header of M, or a module it does not link, does not
# compile, and a public header that includes a private one fails in its first outside user.
set(CELLAR_INCLUDE_ROOT ${PROJECT_BINARY_DIR}/include)
function(cellar_module_includes module)
  set(src ${PROJECT_SOURCE_DIR}/${module})
  set(pub ${CELLAR_INCLUDE_ROOT}/public/${module})
  set(priv ${CELLAR_INCLUDE_ROOT}/private/${module})
  file(REMOVE_RECURSE ${pub} ${priv})
  file(MAKE_DIRECTORY ${pub}/${module} ${priv})
  file(CREATE_LINK ${src} ${priv}/${module} SYMBOLIC)
  file(STRINGS ${src}/PUBLIC_HEADERS lines)
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "#.*" "" header "${line}")
    string(STRIP "${header}" header)
    if(header)
      file(CREATE_LINK ${src}/${header} ${pub}/${module}/${header} SYMBOLIC)
    endif()
  endforeach()
  set_property(DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
               ${src}/PUBLIC_HEADERS)
endfunction()

# cellar_library(NAME SOURCES ... DEPS ... [FRIEND_OF MODULE...]): the library of the module in
# the current folder. FRIEND_OF grants the private headers of another module (scripts/check-includes,
# FRIENDS, says which and why).
function(cellar_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;FRIEND_OF" ${ARGN})
  get_filename_component(module ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  cellar_module_includes(${module})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CELLAR_INCLUDE_ROOT}/public/${module}
                             PRIVATE ${CELLAR_INCLUDE_ROOT}/private/${module})
  foreach(friend IN LISTS ARG_FRIEND_OF)
    target_include_directories(${name} PRIVATE ${CELLAR_INCLUDE_ROOT}/private/${friend})
  endforeach()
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
