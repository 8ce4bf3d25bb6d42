// What the bench_storage benchmarks share: real generated and traced buildings, made once and
// kept under /tmp (like bench_tracer's rooms), so that every measurement runs on records a real
// trace wrote (the LZ4 ratios are those of real impacts, not of synthetic ones).
//
// bench_storage is one Google Benchmark program built from every source in bench/storage/
// (bench/storage/CMakeLists.txt); each source registers its own benchmarks. Environment:
//   CELLAR_BENCH_STORAGE_PRESET   building to generate (default lshape)
//   CELLAR_BENCH_STORAGE_PHOTONS  photons per light of the traced building (default 20000)
//
// Not thread-safe: call from the benchmark set-up (Google Benchmark runs one benchmark at a time).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar::bench {

std::string StoragePreset();
uint32_t StoragePhotonsPerLight();

// The directory of `preset`, generated on first use (kept between runs). Never traced: copy it
// (CopyDatabase) before tracing.
Status GeneratedBuilding(const std::string& preset, std::string* dir);

// The directory of `preset` traced with `photons_per_light` in the default layout (cellar24, raw),
// generated and traced on first use, kept between runs.
Status TracedBuilding(const std::string& preset, uint32_t photons_per_light, std::string* dir);

// Every impact block of a traced building, decoded, in key order: the blocks the tracer wrote
// (at most 65,536 impacts each).
Status ReadImpactBlocks(const std::string& dir, std::vector<std::vector<PhotonImpact>>* blocks);

// Replaces `to` by a copy of the database directory `from`.
Status CopyDatabase(const std::string& from, const std::string& to);

// Size of the database's data file (data.mdb), bytes; 0 when it cannot be read.
uint64_t DatabaseFileBytes(const std::string& dir);

// A fresh, empty directory under /tmp for one benchmark's scratch databases (removed first when
// it exists).
std::string ScratchDir(const std::string& name);

}  // namespace cellar::bench
