# Google Benchmark suites; the binaries land in build/bench/. Benchmarks measure internals on
# purpose: they see every module's private headers, and bench/'s own helpers.
file(MAKE_DIRECTORY ${CELLAR_INCLUDE_ROOT}/bench)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/bench ${CELLAR_INCLUDE_ROOT}/bench/bench SYMBOLIC)
add_library(cellar_bench_includes INTERFACE)
target_include_directories(cellar_bench_includes INTERFACE ${CELLAR_INCLUDE_ROOT}/bench)
foreach(module base engine schema accel modeler tracer render audit)
  target_include_directories(cellar_bench_includes INTERFACE
                             ${CELLAR_INCLUDE_ROOT}/private/${module})
endforeach()
link_libraries(cellar_bench_includes)
add_executable(bench_kdtree bench_kdtree.cc)
target_link_libraries(bench_kdtree PRIVATE cellar_render benchmark::benchmark cellar_warnings
                      cellar_opt)

add_executable(bench_tracer bench_tracer.cc)
target_link_libraries(bench_tracer PRIVATE cellar_tracer cellar_modeler benchmark::benchmark
                      cellar_warnings cellar_opt)

add_executable(bench_accel bench_accel.cc)
target_link_libraries(bench_accel PRIVATE cellar_accel cellar_modeler benchmark::benchmark
                      cellar_warnings cellar_opt)

add_executable(bench_render bench_render.cc)
target_link_libraries(bench_render PRIVATE cellar_render cellar_tracer cellar_modeler
                      benchmark::benchmark cellar_warnings cellar_opt)

# Lights per room from each light-visibility method (docs/results.md, Light visibility).
add_executable(light_visibility_counts light_visibility_counts.cc)
target_link_libraries(light_visibility_counts PRIVATE cellar_tracer cellar_warnings cellar_opt)

add_subdirectory(storage)

# A luminaire's direction draw and intensity (schema/intensity_table.h).
add_executable(bench_intensity_table bench_intensity_table.cc)
target_link_libraries(bench_intensity_table PRIVATE cellar_schema benchmark::benchmark
                      cellar_warnings cellar_opt)

# The Duplex rewritten in IFC4 for bench/ifc/run (IFC++'s writer).
add_executable(rewrite_ifc4 ifc/rewrite_ifc4.cc)
target_link_libraries(rewrite_ifc4 PRIVATE IfcPlusPlus::IfcPlusPlus cellar_warnings cellar_opt)
# What Assimp makes of a file, as the import reads it (bench/ifc/run: an IFC4 table).
add_executable(assimp_read ifc/assimp_read.cc)
target_link_libraries(assimp_read PRIVATE PkgConfig::ASSIMP cellar_warnings cellar_opt)
