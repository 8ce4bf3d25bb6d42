# libFuzzer harnesses (clang only). Build and run, for example:
#   cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
#         -DCMAKE_BUILD_TYPE=Debug -DCELLAR_FUZZ=ON -DCELLAR_SANITIZE=address,undefined \
#         -DCELLAR_BENCH=OFF -DBUILD_TESTING=OFF
#   cmake --build build-fuzz --target fuzz_record_decode fuzz_camera_args fuzz_probe_args
#   build-fuzz/fuzz/fuzz_record_decode -max_total_time=120 fuzz/corpus/record_decode
#   build-fuzz/fuzz/fuzz_camera_args -max_total_time=120 fuzz/corpus/camera_args
#   build-fuzz/fuzz/fuzz_probe_args -max_total_time=120 fuzz/corpus/probe_args
# (libFuzzer writes new inputs into the corpus directory given; copy it elsewhere to keep the
# checked-in seeds small.)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CELLAR_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

# A harness sees the public headers of what it links, their private headers too (it tests
# them), and cli/'s header-only parsers.
function(cellar_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN} cellar_warnings)
  target_include_directories(${name} PRIVATE ${CELLAR_INCLUDE_ROOT}/public/cli)
  foreach(lib IN LISTS ARGN)
    string(REGEX REPLACE "^cellar_" "" module ${lib})
    target_include_directories(${name} PRIVATE ${CELLAR_INCLUDE_ROOT}/private/${module})
  endforeach()
endfunction()

# The libraries the harnesses reach get coverage instrumentation too.
foreach(lib cellar_engine cellar_schema cellar_accel cellar_render)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()

cellar_fuzzer(fuzz_record_decode cellar_schema)
cellar_fuzzer(fuzz_camera_args cellar_render)  # cli/camera_args.h: header-only, render's CameraSpec
cellar_fuzzer(fuzz_probe_args cellar_render)  # cli/probe_args.h: header-only, render's ProbePoint
