# Google Benchmark suites; the binaries land in build/bench/.
add_executable(bench_kdtree bench_kdtree.cc)
target_link_libraries(bench_kdtree PRIVATE cellar_render benchmark::benchmark cellar_warnings
                      cellar_opt)

add_executable(bench_tracer bench_tracer.cc)
target_link_libraries(bench_tracer PRIVATE cellar_tracer cellar_modeler benchmark::benchmark
                      cellar_warnings cellar_opt)

add_executable(bench_accel bench_accel.cc)
target_link_libraries(bench_accel PRIVATE cellar_accel cellar_modeler benchmark::benchmark
                      cellar_warnings cellar_opt)

# LMDB options (WRITEMAP, sync modes, inline against overflow values, free-page reuse). To be
# folded into bench_storage (bench/storage/) once that program exists; until then its own binary.
add_executable(bench_lmdb_options storage/lmdb_options.cc)
target_link_libraries(bench_lmdb_options PRIVATE cellar_engine benchmark::benchmark_main
                      benchmark::benchmark cellar_warnings cellar_opt)
