#include "cli/trace_command.h"

#include <cstdio>
#include <memory>

#include "cli/errors.h"
#include "cli/format.h"
#include "schema/impact_layouts.h"

namespace cellar {
namespace {

const Choices<ImpactLayout>& ImpactLayoutChoices() {
  static const Choices<ImpactLayout> choices = [] {
    Choices<ImpactLayout> c;
    for (uint8_t i = 0; i < kImpactLayoutCount; ++i) {
      c.emplace_back(ImpactLayoutName(ImpactLayout(i)), ImpactLayout(i));
    }
    return c;
  }();
  return choices;
}

const Choices<Codec>& ImpactCodecChoices() {
  static const Choices<Codec> choices = {{ImpactCodecName(Codec::kRaw), Codec::kRaw},
                                         {ImpactCodecName(Codec::kLz4), Codec::kLz4}};
  return choices;
}

std::string MemoryLine(uint64_t anon, uint64_t file) {
  return "peak memory " + Bytes(anon) + " allocated (RssAnon), " + Bytes(file) +
         " mapped database pages (RssFile)";
}

}  // namespace

void SetupTraceCommand(CLI::App& app) {
  auto o = std::make_shared<TraceCommandOptions>();
  o->trace.progress = true;
  CLI::App* cmd = app.add_subcommand(
      "trace", "Trace photons room by room (resumes an interrupted trace where it stopped)");
  AddDatabaseArgument(*cmd, &o->db);
  cmd->add_option("--photons-per-light", o->trace.photons_per_light,
                  "Photons emitted by each light")
      ->capture_default_str()
      ->check(IntegerBetween(1, UINT32_MAX));
  AddThreadsOption(*cmd, &o->trace.threads,
                   "Threads that trace photons and build the rooms ahead; the commits run on a "
                   "writer thread of their own");
  cmd->add_option("--max-bounces", o->trace.max_bounces, "Reflections after which a path stops")
      ->capture_default_str()
      ->check(IntegerBetween(0, UINT32_MAX));
  cmd->add_option("--seed", o->trace.seed, "Seed of the photons' random numbers")
      ->capture_default_str()
      ->check(UnsignedInteger());
  cmd->add_option("--block-photons", o->trace.pending_block_photons,
                  "Photons per pending block (the paper's MAX_TMP_PHOTONS)")
      ->capture_default_str()
      ->check(IntegerBetween(1, UINT32_MAX));
  cmd->add_option("--portal-rows", o->trace.portal_rows, "Rows of the write-combining portal table")
      ->capture_default_str()
      ->check(IntegerBetween(1, UINT32_MAX));
  AddChoiceOption(*cmd, "--impact-layout", &o->impact_layout, ImpactLayoutChoices(),
                  std::string("Impact record layout: cellar24 (24 bytes, read in place), jensen20 "
                              "(20 bytes, no normal), quantized16 (16 bytes, 16-bit positions "
                              "over the block's bounds), room16 (16 bytes, 20-bit positions "
                              "over the room's bounds); default ") +
                      ImpactLayoutName(kDefaultImpactBlockCoding.layout) +
                      " for a new trace, a resumed one keeps its own");
  AddChoiceOption(*cmd, "--impact-blocks", &o->impact_codec, ImpactCodecChoices(),
                  std::string("Impact blocks stored raw or LZ4-compressed; default ") +
                      ImpactCodecName(kDefaultImpactBlockCoding.codec));
  cmd->add_option("--visibility-rays", o->trace.light_samples_per_portal,
                  "Light visibility rays aimed at each portal per light and room it reaches, "
                  "after the photons (0: only what unreflected photons record); a resumed trace "
                  "keeps its own")
      ->capture_default_str()
      ->check(IntegerBetween(0, 4096));
  cmd->add_flag("--restart", o->trace.restart, "Discard an earlier trace and start over");
  AddAccelOptions(*cmd, &o->accel);
  AddStorageOptions(*cmd, &o->storage);
  cmd->callback([o] { ExitWith(RunTraceCommand(*o)); });
}

int RunTraceCommand(const TraceCommandOptions& a) {
  TraceOptions options = a.trace;
  options.accel = a.accel.accel;
  options.cache_bytes = a.accel.cache_bytes();
  if (a.impact_layout || a.impact_codec) {
    ImpactBlockCoding coding = kDefaultImpactBlockCoding;
    if (a.impact_layout) coding.layout = *a.impact_layout;
    if (a.impact_codec) coding.codec = *a.impact_codec;
    options.impact_blocks = coding;
  }
  std::unique_ptr<BuildingDb> db;
  Status s = OpenForJob(a.db, a.storage, "cellar trace", &db);
  if (!s.ok()) return Fail(s);
  TraceSummary sum;
  s = TraceBuilding(*db, options, &sum);
  if (s.IsNoSpace()) {
    return Fail(
        s.WithContext("trace stopped; the database is intact at its last room commit, "
                      "run `cellar trace` again once there is room"));
  }
  if (!s.ok()) return Fail(s);
  if (sum.already_complete) {
    std::printf("trace of %s is already complete (use --restart to trace again)\n", a.db.c_str());
    return kExitSuccess;
  }
  std::printf(
      "traced %s paths in %s room visits (%s loads from disk): %s impacts, %s portal crossings, "
      "%s, %s impacts/s; %s\n",
      Thousands(sum.emitted_paths).c_str(), Thousands(sum.room_visits).c_str(),
      Thousands(sum.room_loads).c_str(), Thousands(sum.impacts).c_str(),
      Thousands(sum.portal_crossings).c_str(), Duration(sum.seconds).c_str(),
      Thousands(uint64_t(sum.seconds > 0 ? double(sum.impacts) / sum.seconds : 0)).c_str(),
      MemoryLine(sum.peak_anon_bytes, sum.peak_file_bytes).c_str());
  std::printf("caustic photons (light, mirrors only, then a diffuse surface): %s of the impacts\n",
              Thousands(sum.caustic_impacts).c_str());
  std::printf(
      "time: %.2f s loading rooms, %.2f s building acceleration structures, %.2f s "
      "propagating, %.2f s committing (%s transactions); %s loads built ahead, %s guesses "
      "dropped; %s visits read the room's stored grid; %s small visits traced in %s batches\n",
      sum.load_seconds, sum.accel_seconds, sum.propagate_seconds, sum.commit_seconds,
      Thousands(sum.commits).c_str(), Thousands(sum.prefetched_loads).c_str(),
      Thousands(sum.dropped_prefetches).c_str(), Thousands(sum.grid_loads).c_str(),
      Thousands(sum.batched_visits).c_str(), Thousands(sum.batches).c_str());
  if (sum.light_ray_loads > 0) {
    std::printf(
        "light visibility: %s rays in %s room loads found %s (light, room) pairs, %s of them "
        "not found by photons, in %s\n",
        Thousands(sum.light_rays).c_str(), Thousands(sum.light_ray_loads).c_str(),
        Thousands(sum.light_ray_pairs).c_str(), Thousands(sum.light_ray_pairs_added).c_str(),
        Duration(sum.light_ray_seconds).c_str());
  }
  return kExitSuccess;
}

}  // namespace cellar
