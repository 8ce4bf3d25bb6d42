# bench_storage: storage layouts and their costs (issue 4, sections 3 and 4). ONE Google Benchmark
# program built from the sources below; each registers its own benchmarks, and
# storage_fixture.h gives them the generated and traced buildings they share. Add a source per
# trade-off (one line each). Run: build/bench/bench_storage --benchmark_format=json
add_executable(bench_storage
  storage_fixture.cc
  impact_layouts.cc  # BM_ImpactEncode, BM_ImpactDecode, BM_ImpactWriteRead
  block_sizes.cc     # BM_PendingBlockWriteRead, BM_TraceBlockPhotons, BM_TracePortalRows
  lmdb_options.cc    # BM_Commit, BM_ValueWrite, BM_ValueRead, BM_FreePageReuse
)
target_link_libraries(bench_storage PRIVATE cellar_tracer cellar_modeler benchmark::benchmark
                      benchmark::benchmark_main cellar_warnings cellar_opt)
# The program lands beside the other benchmarks, in build/bench/.
set_target_properties(bench_storage PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
