#include "tracer/trace.h"

#include <malloc.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <unordered_map>

#include "accel/room_accel.h"
#include "accel/room_cache.h"
#include "base/progress.h"
#include "engine/process_memory.h"
#include "schema/room_work.h"
#include "tracer/commit_thread.h"
#include "tracer/light_visibility.h"
#include "tracer/plan.h"
#include "tracer/portal_queue.h"
#include "tracer/propagate.h"
#include "tracer/room_prefetch.h"
#include "tracer/visit_accel.h"
#include "tracer/visit_records.h"
#include "tracer/visit_scheduler.h"

namespace cellar {
namespace {

using Clock = std::chrono::steady_clock;

// A buffer of chunk results of more chunks than this (about 130,000 photons) is freed once its
// visit is written, so that a large visit's memory does not stay with the process.
constexpr size_t kKeptResultChunks = 256;
// Visits of fewer than kSmallVisitPhotons (visit_scheduler.h) share one write transaction, up to
// kGroupVisits visits or kGroupPhotons photons. The group holds the same records the visits would
// have committed one by one; a crash loses the whole group, which the resumed run redoes
// identically.
constexpr uint32_t kGroupVisits = 64;
constexpr uint64_t kGroupPhotons = 65536;

// See TrimHeapIfGrown.
constexpr uint64_t kTrimGrowthBytes = uint64_t(64) << 20;

// Rooms decoded and built ahead of their visits, on guesses of the scheduler's next picks.
constexpr size_t kPrefetchedRooms = 2;

class Tracer {
 public:
  Tracer(BuildingDb& db, const TraceOptions& options, TraceSummary* summary)
      : db_(db),
        t_(db.tables()),
        options_(options),
        summary_(summary),
        queue_(options.portal_rows, options.pending_block_photons),
        cache_(options.cache_bytes) {}

  Status Run();

 private:
  Status PrepareRun();
  // The scheduler and the rooms' grids, from the database's work (ScanRoomWork).
  Status LoadWork();
  // One visit of `room`: alone (its own read transaction and commit) or as part of `group`, a
  // write transaction that holds several small visits and is committed by the caller.
  Status VisitRoom(uint32_t room, WriteTransaction* group);
  // Visits rooms while the scheduler keeps picking small ones, all in one transaction.
  Status VisitSmallRooms(uint32_t first_room);
  // The visits of `rooms` (two or more, no two of them neighbours) in `group`: read in turn,
  // decoded, built and traced together (a task per room), written in turn.
  Status VisitBatch(const std::vector<uint32_t>& rooms, WriteTransaction& group);
  // PlanVisit (visit_records.h) with the trace's settings.
  Status PlanVisit(const Transaction& txn, uint32_t id, VisitPlan* plan) const {
    return cellar::PlanVisit(txn, t_, config_.photons_per_light, options_.max_photons_per_visit, id,
                             plan);
  }
  // MergeVisit (visit_records.h) through the tracer's portal queue, counting caustic impacts.
  VisitWrite MergeVisit(uint32_t id, const Room& room, VisitPlan&& plan,
                        const std::vector<ChunkResult>& results, bool from_disk) {
    VisitWrite w = cellar::MergeVisit(id, room, std::move(plan), results, from_disk, &queue_,
                                      &summary_->caustic_impacts);
    // A room's geometry does not change during a trace: its frame is computed on its first visit.
    auto [frame, fresh] = impact_frames_.try_emplace(id);
    if (fresh) frame->second = RoomImpactFrameOf(room);
    w.impact_frame = frame->second;
    return w;
  }
  // The scheduler's view after the visit `w` (its work done, its neighbours' work added).
  void ApplyToSchedule(const VisitWrite& w) {
    schedule_.ApplyVisit(w.room, w.emitted, w.consumed, w.blocks);
  }
  // Adds a visit to the run's summary.
  void CountVisit(const RoomStats& delta, bool from_disk);
  RoomContext ContextOf(const Room& room, const RoomAccel& accel) const;
  // Traces one chunk of a visit into *out (cleared first).
  void TraceChunk(const RoomContext& ctx, const WorkChunk& w, ChunkResult* out) const;
  // After a visit's results: unless the room the scheduler will pick next was guessed (or is
  // cached), copies its record and starts decoding and building it (Prefetch), dropping a wrong
  // guess if both slots are taken. `group`: the transaction of the group the current visit
  // belongs to, or null.
  void StartPrefetch(uint32_t current, const Transaction* group);
  // Starts decoding and building `next`, reading its record through `txn` (or a read transaction
  // of its own when null).
  void Prefetch(uint32_t next, const Transaction* txn);
  // Drops the prefetched room of `p` (waiting for its task).
  void DropPrefetch(RoomPrefetch& p);
  // Gives g->room the structure `want`, read through `txn`. With `--accel embree`, a grid that
  // cannot be read or does not match its room (`cellar verify` reports it, `cellar reindex`
  // mends it) gives way to what the visit would use without a grid, and the room is not offered
  // its grid again: a resumed run, offering it once more, comes to the same structure.
  Status LoadAccel(uint32_t room, VisitAccel want, const Transaction& txn, LoadedRoomGeometry* g);
  // The view of `room`'s grid record through `txn` (left empty when there is none; with
  // `--accel embree` also when it cannot be read, which then counts as a grid that fails).
  Status ReadGridRecord(const Transaction& txn, uint32_t room, MappedBytes* record,
                        std::string* where) const;
  // LoadAccel's work from a grid record already read (`record`, named `where`; it must stay
  // valid during the call), without touching the tracer's state: *grid_failed says the grid gave
  // way. Thread-safe for distinct rooms (a visit of a batch runs it on its task).
  Status GiveStructure(uint32_t room, VisitAccel want, ByteView record, const std::string& where,
                       LoadedRoomGeometry* g, bool* grid_failed) const;
  // WriteVisit (visit_records.h) in the trace's impact coding. One write at a time: on the
  // writer thread, or on this one in a group once the write in flight has ended.
  Status WriteVisit(WriteTransaction& txn, const VisitWrite& w) {
    return cellar::WriteVisit(txn, t_, {config_.impact_layout, config_.impact_codec}, w,
                              &staged_impacts_);
  }
  // Commits `w` on the writer thread, after the write before it has ended.
  Status StartWrite(VisitWrite&& w);
  // Waits for the write in flight, if any; its error, if it failed.
  Status FinishWrite();
  // Returns the allocator's free memory to the system when the process has grown.
  void TrimHeapIfGrown();
  uint64_t anon_after_trim_ = 0;
  void ReportProgress(bool final_line);

  BuildingDb& db_;
  const BuildingTables& t_;
  TraceOptions options_;
  TraceSummary* summary_;
  TraceConfig config_;
  std::unique_ptr<RayDevice> device_;
  PortalQueue queue_;
  RoomCache cache_;
  // Rooms validated once this run, and grids found to match them: a reload (most loads are)
  // skips Room::Validate and the grid's check. Mutable: a thread-safe memo, which the const
  // loaders the batch tasks call add to.
  mutable ValidatedRooms validated_;
  uint32_t room_count_ = 0;
  // Which room to visit next: fed only by the scan of the durable state and the visits' outcomes.
  VisitScheduler schedule_;
  std::vector<bool> has_grid_;  // the room has a stored grid (and it has not failed)
  std::unordered_map<uint32_t, PhotonFrame> impact_frames_;  // by room, from its first visit
  uint64_t total_paths_ = 0;    // photons_per_light * lights
  // Chunk results, two buffers: a visit fills one while the other may still be being written.
  std::vector<ChunkResult> result_buffers_[2];
  int fill_buffer_ = 0;
  std::vector<PhotonImpact> staged_impacts_;  // one impact block being written (writer only)
  std::unique_ptr<tbb::task_arena> arena_;
  // Rooms being decoded and built for the next visits. After arena_: their tasks end before the
  // arena goes.
  std::array<RoomPrefetch, kPrefetchedRooms> prefetch_;
  RoomPrefetch* PrefetchOf(uint32_t room) {
    for (RoomPrefetch& p : prefetch_) {
      if (p.active() && p.room() == room) return &p;
    }
    return nullptr;
  }
  PeakMemory peak_;
  Clock::time_point start_;
  ProgressReporter progress_{"trace", options_.progress};
  uint64_t traced_photons_ = 0;  // emitted and taken from pending blocks, this run (progress)
  // The visit being committed on the writer thread, and its transaction's outcome. Declared last:
  // destroyed first, so that a write in flight ends before what it reads.
  VisitWrite in_flight_;
  CommitThread writer_;
};

Status Tracer::PrepareRun() {
  if (options_.photons_per_light == 0) {
    return Status::InvalidArgument("--photons-per-light must be at least 1");
  }
  if (options_.pending_block_photons == 0 || options_.portal_rows == 0) {
    return Status::InvalidArgument("pending block size and portal rows must be at least 1");
  }
  const BuildingMeta& meta = db_.meta();
  room_count_ = meta.room_count;

  TraceConfig wanted;
  wanted.seed = options_.seed;
  wanted.photons_per_light = options_.photons_per_light;
  wanted.max_bounces = options_.max_bounces;
  wanted.pending_block_photons = options_.pending_block_photons;
  wanted.portal_rows = options_.portal_rows;
  const ImpactBlockCoding coding = options_.impact_blocks.value_or(kDefaultImpactBlockCoding);
  wanted.impact_layout = coding.layout;
  wanted.impact_codec = coding.codec;

  TraceConfig existing;
  bool has_config = false;
  {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&rt));
    Status s = ReadTraceConfig(rt, t_, &existing);
    if (s.ok()) {
      has_config = true;
    } else if (!s.IsNotFound()) {
      return s;
    }
  }
  if (has_config && !options_.restart) {
    if (existing.seed != wanted.seed || existing.photons_per_light != wanted.photons_per_light ||
        existing.max_bounces != wanted.max_bounces) {
      return Status::InvalidArgument(
          db_.path() + " holds a trace with other settings (" +
          std::to_string(existing.photons_per_light) + " photons per light, seed " +
          std::to_string(existing.seed) + ", max bounces " + std::to_string(existing.max_bounces) +
          "); resume it with those settings or start over with --restart");
    }
    const ImpactBlockCoding stored{existing.impact_layout, existing.impact_codec};
    if (options_.impact_blocks && *options_.impact_blocks != stored) {
      return Status::InvalidArgument(db_.path() + " holds a trace whose impacts are " +
                                     ImpactBlockCodingName(stored) +
                                     "; resume it with that layout or start over with --restart");
    }
    config_ = existing;
    return Status::OK();
  }

  // A new trace: forget every result of an earlier one, then record the light count of each room
  // that has a light of non-zero power as emission progress, so that resuming never needs to open
  // every room again. The plan (tracer/plan.h) checks the portals; a room whose lights are all
  // dark gets no progress record, so no photon is emitted there, and a room no emitting light
  // reaches through the portals is never loaded.
  config_ = wanted;
  std::vector<std::pair<uint32_t, uint32_t>> lit_rooms;  // (room, lights)
  {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&rt));
    ScenePlan plan;
    CELLAR_RETURN_IF_ERROR(ComputeScenePlan(rt, t_, room_count_, &plan));
    for (const RoomPlan& r : plan.rooms) {
      if (r.emitting_lights > 0) lit_rooms.emplace_back(r.id, r.lights);
    }
  }
  return db_.env().Update([&](WriteTransaction& txn) -> Status {
    for (const Table* table :
         {&t_.pending, &t_.impacts, &t_.maps, &t_.rays, &t_.lightvis, &t_.stats, &t_.run}) {
      CELLAR_RETURN_IF_ERROR(txn.Clear(*table));
    }
    CELLAR_RETURN_IF_ERROR(WriteTraceConfig(txn, t_, config_));
    if (options_.light_samples_per_portal > 0) {
      CELLAR_RETURN_IF_ERROR(
          WriteLightRayProgress(txn, t_, LightRayProgress{options_.light_samples_per_portal, 0}));
    }
    for (auto [room, lights] : lit_rooms) {
      EmissionProgress e;
      e.emitted.assign(lights, 0);
      CELLAR_RETURN_IF_ERROR(WriteEmissionProgress(txn, t_, room, e));
    }
    return Status::OK();
  });
}

Status Tracer::LoadWork() {
  std::vector<RoomWork> rooms;
  {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&rt));
    CELLAR_RETURN_IF_ERROR(ScanRoomWork(rt, t_, config_, room_count_, &rooms));
  }
  total_paths_ = 0;
  has_grid_.assign(room_count_, false);
  for (uint32_t r = 0; r < room_count_; ++r) {
    total_paths_ += uint64_t(config_.photons_per_light) * rooms[r].emitting_lights;
    has_grid_[r] = rooms[r].has_grid;
  }
  schedule_ = VisitScheduler(std::move(rooms), options_.max_photons_per_visit);
  return Status::OK();
}

RoomContext Tracer::ContextOf(const Room& room, const RoomAccel& accel) const {
  RoomContext ctx;
  ctx.room = &room;
  ctx.accel = &accel;
  ctx.seed = config_.seed;
  ctx.max_bounces = config_.max_bounces;
  ctx.has_mirrors = RoomHasMirrors(room);
  ctx.has_outside = RoomHasOutside(room);
  return ctx;
}

void Tracer::TraceChunk(const RoomContext& ctx, const WorkChunk& w, ChunkResult* out) const {
  out->Clear();
  if (w.emission) {
    EmitAndPropagate(ctx, w.light_index, w.first, w.count, config_.photons_per_light, out);
  } else {
    PropagatePending(ctx, w.pending, w.pending_count, out);
  }
}

void Tracer::CountVisit(const RoomStats& delta, bool from_disk) {
  summary_->room_visits++;
  summary_->room_loads += from_disk ? 1 : 0;
  summary_->emitted_paths += delta.emitted_paths;
  summary_->impacts += delta.impacts;
  summary_->portal_crossings += delta.photons_out;
  traced_photons_ += delta.emitted_paths + delta.photons_in;
}

Status Tracer::VisitRoom(uint32_t id, WriteTransaction* group) {
  auto since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  Clock::time_point phase = Clock::now();
  // The structure depends only on the durable state (this visit's photons, the room's grid),
  // never on what the cache or the prefetch happen to hold, so a resumed run casts the same rays
  // through the same structures.
  auto accel_for = [&](const Room& room) {
    return ChooseVisitAccel(options_.accel, has_grid_[id], schedule_.VisitPhotons(id),
                            room.triangles.size());
  };
  std::shared_ptr<const LoadedRoomGeometry> loaded = cache_.Get(id);
  // A cached room whose structure is not this visit's keeps its geometry; only the structure is
  // made again.
  std::shared_ptr<const LoadedRoomGeometry> rebuild;
  if (loaded && AccelOf(*loaded) != accel_for(loaded->room)) rebuild = std::move(loaded);
  const bool from_disk = loaded == nullptr && rebuild == nullptr;
  std::shared_ptr<LoadedRoomGeometry> decoded;  // prefetched without its structure (a grid's)
  if (RoomPrefetch* p = PrefetchOf(id)) {
    // Built while earlier visits traced or committed: only the time still spent waiting counts.
    std::shared_ptr<LoadedRoomGeometry> prefetched;
    Status built = p->Take(&prefetched);
    summary_->accel_seconds += since(phase);
    phase = Clock::now();
    if (from_disk) {
      CELLAR_RETURN_IF_ERROR(built);
      if (AccelOf(*prefetched) == accel_for(prefetched->room)) {
        summary_->prefetched_loads++;
        if (prefetched->accel) {
          loaded = std::move(prefetched);
          cache_.Put(id, loaded);
        } else {
          decoded = std::move(prefetched);
        }
      } else {
        summary_->dropped_prefetches++;
      }
    } else {
      summary_->dropped_prefetches++;
    }
  }
  // A visit alone reads in its own read transaction; a visit of a group reads through the
  // group's write transaction, which holds what the group's earlier visits wrote.
  ReadTransaction own;
  if (group == nullptr) {
    // What this visit reads must include the write in flight when that write changed it. And
    // this visit's photons and those of the write in flight share the bound of one visit
    // (max_photons_per_visit): their results are in memory together. Both waits come before the
    // read transaction begins: the write may have to grow the map, which waits for every
    // transaction to end (CheckNoTransactionHeld).
    if (writer_.busy() &&
        (in_flight_.Touches(id) ||
         in_flight_.photons + schedule_.MaxPlannedPhotons(id) > schedule_.MaxVisitPhotons())) {
      const Clock::time_point wait = Clock::now();
      CELLAR_RETURN_IF_ERROR(FinishWrite());
      summary_->commit_seconds += since(wait);
      phase = Clock::now();
    }
    CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&own));
  }
  const Transaction& rt = group ? static_cast<const Transaction&>(*group) : own;
  if (loaded == nullptr) {
    std::shared_ptr<LoadedRoomGeometry> fresh = std::move(decoded);
    if (fresh == nullptr) {
      fresh = std::make_shared<LoadedRoomGeometry>();
      if (rebuild) {
        fresh->CopyRoomOf(*rebuild);
        rebuild.reset();
      } else {
        CELLAR_RETURN_IF_ERROR(
            ReadRoom(rt, t_, id, &fresh->room, &validated_, &fresh->record_checksum));
      }
    }
    summary_->load_seconds += since(phase);
    phase = Clock::now();
    CELLAR_RETURN_IF_ERROR(LoadAccel(id, accel_for(fresh->room), rt, fresh.get()));
    summary_->accel_seconds += since(phase);
    phase = Clock::now();
    loaded = std::move(fresh);
    cache_.Put(id, loaded);
  }
  const Room& loaded_room = loaded->room;

  VisitPlan plan;
  CELLAR_RETURN_IF_ERROR(PlanVisit(rt, id, &plan));
  CELLAR_RETURN_IF_ERROR(CheckEmissionProgress(id, plan.progress, loaded_room));

  summary_->load_seconds += since(phase);
  phase = Clock::now();

  // The next room, guessed as the scheduler would pick it if this visit sent no photons to the
  // others, is decoded and built while this visit propagates. A wrong guess only costs the
  // work: the visit after this one checks the room and its builder.
  if (options_.accel == AccelKind::kEmbree) {
    std::array<int, kPrefetchedRooms> guesses;
    schedule_.PickRooms(id, plan.photons(), guesses.data(), guesses.size());
    auto guessed = [&](uint32_t room) {
      return std::find(guesses.begin(), guesses.end(), int(room)) != guesses.end();
    };
    for (RoomPrefetch& p : prefetch_) {
      if (p.active() && !guessed(p.room())) DropPrefetch(p);
    }
    for (int g : guesses) {
      if (g >= 0 && !cache_.Contains(uint32_t(g)) && PrefetchOf(uint32_t(g)) == nullptr) {
        Prefetch(uint32_t(g), &rt);
      }
    }
  }

  // Trace.
  const RoomContext ctx = ContextOf(loaded_room, *loaded->accel);
  // Exactly this visit's chunks: a large visit's results are not kept for the next ones.
  std::vector<ChunkResult>& results = result_buffers_[fill_buffer_];
  results.resize(plan.chunks.size());
  // Isolated: while it waits for its chunks, this thread never picks up the prefetch's task,
  // which would hold the visit back by a whole BVH build.
  arena_->execute([&] {
    tbb::this_task_arena::isolate([&] {
      tbb::parallel_for(size_t(0), plan.chunks.size(),
                        [&](size_t i) { TraceChunk(ctx, plan.chunks[i], &results[i]); });
    });
  });
  peak_.Sample();
  summary_->propagate_seconds += since(phase);
  phase = Clock::now();
  // The pending views die here (or, in a group, at this visit's first write); everything needed
  // was copied into the results.
  if (group == nullptr) own.Close();

  VisitWrite w = MergeVisit(id, loaded_room, std::move(plan), results, from_disk);
  w.results = &results;

  // The scheduler's view after this visit. Updated before the commit so that the next room can
  // be read and its BVH built while this visit commits; if the commit fails the run stops.
  ApplyToSchedule(w);
  StartPrefetch(id, group);
  CountVisit(w.delta, from_disk);

  if (group != nullptr) {
    CELLAR_RETURN_IF_ERROR(WriteVisit(*group, w));
  } else {
    CELLAR_RETURN_IF_ERROR(StartWrite(std::move(w)));
  }
  summary_->commit_seconds += since(phase);
  return Status::OK();
}

Status Tracer::FinishWrite() {
  if (!writer_.busy()) return Status::OK();
  Status s = writer_.Wait();
  if (s.ok()) summary_->commits++;
  in_flight_ = VisitWrite();
  // The buffer that write read: a large visit's results are not kept for the next ones.
  std::vector<ChunkResult>& written = result_buffers_[1 - fill_buffer_];
  if (written.size() > kKeptResultChunks) {
    written.clear();
    written.shrink_to_fit();
  }
  return s;
}

Status Tracer::StartWrite(VisitWrite&& w) {
  // One write in flight at a time, in visit order: the database goes through the same
  // sequence of commits as with no writer thread, so a crash leaves it at a visit boundary.
  CELLAR_RETURN_IF_ERROR(FinishWrite());
  in_flight_ = std::move(w);
  fill_buffer_ = 1 - fill_buffer_;  // the next visit fills the other buffer
  writer_.Start([this] {
    return db_.env().Update([&](WriteTransaction& txn) { return WriteVisit(txn, in_flight_); });
  });
  return Status::OK();
}

void Tracer::StartPrefetch(uint32_t current, const Transaction* group) {
  // Only Embree's BVH is worth it (a grid loads 10 to 20 times faster), and only for a room the
  // next visit would otherwise load. The room's stored record is copied here, through the
  // group's transaction or a read transaction closed before the commit (the map cannot grow
  // while a transaction is open); decoding it and building its BVH run on the arena, with no
  // transaction.
  if (options_.accel != AccelKind::kEmbree) return;
  const int next = schedule_.PickRoom();
  if (next < 0 || uint32_t(next) == current || cache_.Contains(uint32_t(next))) return;
  if (PrefetchOf(uint32_t(next)) != nullptr) return;  // guessed right
  // A wrong guess makes room (the first slot: the guess of the nearest visit).
  bool free = false;
  for (const RoomPrefetch& p : prefetch_) free |= !p.active();
  if (!free) DropPrefetch(prefetch_[0]);
  Prefetch(uint32_t(next), group);
}

void Tracer::DropPrefetch(RoomPrefetch& p) {
  std::shared_ptr<LoadedRoomGeometry> unused;
  const Clock::time_point wait = Clock::now();
  (void)p.Take(&unused);  // a room that failed is read again when visited
  summary_->dropped_prefetches++;
  summary_->accel_seconds += std::chrono::duration<double>(Clock::now() - wait).count();
}

Status Tracer::LoadAccel(uint32_t room, VisitAccel want, const Transaction& txn,
                         LoadedRoomGeometry* g) {
  MappedBytes record;
  std::string where;
  if (want.kind == AccelKind::kGrid)
    CELLAR_RETURN_IF_ERROR(ReadGridRecord(txn, room, &record, &where));
  bool grid_failed = false;
  Status s = GiveStructure(room, want, record.bytes(), where, g, &grid_failed);
  if (grid_failed) has_grid_[room] = false;
  if (s.ok() && g->kind == AccelKind::kGrid) summary_->grid_loads++;
  return s;
}

Status Tracer::ReadGridRecord(const Transaction& txn, uint32_t room, MappedBytes* record,
                              std::string* where) const {
  Status s = GetRoomGridRecord(txn, t_, room, record, where);
  if (s.ok() || s.IsNotFound() || options_.accel == AccelKind::kEmbree) return Status::OK();
  return s;
}

Status Tracer::GiveStructure(uint32_t room, VisitAccel want, ByteView record,
                             const std::string& where, LoadedRoomGeometry* g,
                             bool* grid_failed) const {
  *grid_failed = false;
  if (want.kind == AccelKind::kGrid) {
    Status s =
        LoadGridFromRecord(record, where, g->room, &g->accel, &validated_, g->record_checksum);
    if (s.ok()) {
      g->kind = want.kind;
      g->build = want.build;
      return Status::OK();
    }
    if (options_.accel != AccelKind::kEmbree) return s;
    *grid_failed = true;
    want = ChooseVisitAccel(options_.accel, false, schedule_.VisitPhotons(room),
                            g->room.triangles.size());
  }
  g->kind = want.kind;
  g->build = want.build;
  return EmbreeRoomAccel::BuildSharing(*device_, &g->room, &g->accel, want.build);
}

void Tracer::Prefetch(uint32_t next, const Transaction* txn) {
  const Clock::time_point start = Clock::now();
  auto stored = std::make_shared<StoredRoom>();
  {
    ReadTransaction own;
    Status s = txn ? Status::OK() : db_.env().BeginRead(&own);
    if (s.ok()) s = ReadStoredRoom(txn ? *txn : own, t_, next, stored.get());
    if (!s.ok()) return;  // the next visit reads it again and reports the error
  }
  summary_->load_seconds += std::chrono::duration<double>(Clock::now() - start).count();
  for (RoomPrefetch& p : prefetch_) {
    if (!p.active()) {
      p.Start(arena_.get(), device_.get(), &validated_, next, std::move(stored),
              schedule_.VisitPhotons(next), has_grid_[next]);
      return;
    }
  }
}

Status Tracer::VisitBatch(const std::vector<uint32_t>& rooms, WriteTransaction& group) {
  const Clock::time_point start = Clock::now();
  struct Member {
    uint32_t id = 0;
    // The room as the visit traces it: prefetched or cached (with a structure that may not be
    // this visit's), else decoded from `room_record` by the task.
    std::shared_ptr<const LoadedRoomGeometry> given;
    bool from_disk = true;
    MappedBytes room_record, grid_record;  // views through `group`, valid until its next write
    std::string room_where, grid_where;
    VisitPlan plan;
    // Set by the member's task.
    std::shared_ptr<const LoadedRoomGeometry> loaded;
    std::vector<ChunkResult> results;
    Status status;
    bool read_grid = false;    // traced through the stored grid
    bool grid_failed = false;  // the grid could not be read: the visit built a BVH instead
  };
  std::vector<Member> members(rooms.size());
  for (size_t i = 0; i < rooms.size(); ++i) members[i].id = rooms[i];
  auto member_of = [&](uint32_t room) -> Member* {
    for (Member& m : members) {
      if (m.id == room) return &m;
    }
    return nullptr;
  };
  // Rooms the prefetch decoded (and maybe built) are used; the other slots are emptied.
  for (RoomPrefetch& p : prefetch_) {
    if (!p.active()) continue;
    Member* m = member_of(p.room());
    if (m == nullptr) {
      DropPrefetch(p);
      continue;
    }
    std::shared_ptr<LoadedRoomGeometry> prefetched;
    if (p.Take(&prefetched).ok()) {  // a room that failed is decoded again, and reports it
      m->given = std::move(prefetched);
      summary_->prefetched_loads++;
    }
  }
  // Reads, in turn, through the group's transaction: nothing is written until every task ended.
  for (Member& m : members) {
    if (m.given == nullptr) {
      m.given = cache_.Get(m.id);
      m.from_disk = m.given == nullptr;
    }
    if (m.given == nullptr) {
      Status s = GetRoomRecord(group, t_, m.id, &m.room_record, &m.room_where);
      if (s.IsNotFound()) {
        return Status::NotFound("room " + std::to_string(m.id) + " does not exist");
      }
      CELLAR_RETURN_IF_ERROR(s);
    }
    if (has_grid_[m.id] || options_.accel == AccelKind::kGrid) {
      CELLAR_RETURN_IF_ERROR(ReadGridRecord(group, m.id, &m.grid_record, &m.grid_where));
    }
    CELLAR_RETURN_IF_ERROR(PlanVisit(group, m.id, &m.plan));
  }
  summary_->load_seconds += std::chrono::duration<double>(Clock::now() - start).count();
  const Clock::time_point traced = Clock::now();

  // One task per room: decode, structure (ChooseVisitAccel, as a visit alone would choose it),
  // its chunks one after the other. The tasks only read the scheduler's state.
  auto visit = [&](Member& m) {
    std::shared_ptr<LoadedRoomGeometry> fresh;
    const Room* room = m.given ? &m.given->room : nullptr;
    if (room == nullptr) {
      fresh = std::make_shared<LoadedRoomGeometry>();
      m.status = DecodeRoomRecord(m.room_record.bytes(), m.room_where, &fresh->room, &validated_,
                                  &fresh->record_checksum);
      if (!m.status.ok()) return;
      room = &fresh->room;
    }
    m.status = CheckEmissionProgress(m.id, m.plan.progress, *room);
    if (!m.status.ok()) return;
    VisitAccel want = ChooseVisitAccel(options_.accel, has_grid_[m.id],
                                       schedule_.VisitPhotons(m.id), room->triangles.size());
    if (m.given && m.given->accel && AccelOf(*m.given) == want) {
      m.loaded = m.given;
    } else {
      if (fresh == nullptr) {  // prefetched or cached with another structure: its geometry stays
        fresh = std::make_shared<LoadedRoomGeometry>();
        fresh->CopyRoomOf(*m.given);
      }
      m.status = GiveStructure(m.id, want, m.grid_record.bytes(), m.grid_where, fresh.get(),
                               &m.grid_failed);
      if (!m.status.ok()) return;
      m.read_grid = fresh->kind == AccelKind::kGrid;
      m.loaded = std::move(fresh);
    }
    const RoomContext ctx = ContextOf(m.loaded->room, *m.loaded->accel);
    m.results.resize(m.plan.chunks.size());
    for (size_t c = 0; c < m.plan.chunks.size(); ++c) {
      TraceChunk(ctx, m.plan.chunks[c], &m.results[c]);
    }
  };
  arena_->execute([&] {
    tbb::this_task_arena::isolate([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, members.size(), 1),
          [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) visit(members[i]);
          },
          tbb::simple_partitioner());
    });
  });
  peak_.Sample();
  summary_->propagate_seconds += std::chrono::duration<double>(Clock::now() - traced).count();

  // Written in turn, in pick order, as the same visits one after the other would write.
  for (Member& m : members) {
    CELLAR_RETURN_IF_ERROR(m.status);
    if (m.grid_failed) has_grid_[m.id] = false;
    if (m.read_grid) summary_->grid_loads++;
    VisitWrite w = MergeVisit(m.id, m.loaded->room, std::move(m.plan), m.results, m.from_disk);
    w.results = &m.results;
    ApplyToSchedule(w);
    CountVisit(w.delta, m.from_disk);
    CELLAR_RETURN_IF_ERROR(WriteVisit(group, w));
    cache_.Put(m.id, m.loaded);
  }
  summary_->batches++;
  summary_->batched_visits += members.size();
  StartPrefetch(rooms.back(), &group);
  return Status::OK();
}

Status Tracer::VisitSmallRooms(uint32_t first_room) {
  // The group's transaction is this thread's: the write in flight ends first.
  {
    const Clock::time_point wait = Clock::now();
    CELLAR_RETURN_IF_ERROR(FinishWrite());
    summary_->commit_seconds += std::chrono::duration<double>(Clock::now() - wait).count();
  }
  // Retried from the start when the map must grow: the scheduler's view and the summary are
  // put back as they were (the cache may keep rooms loaded meanwhile; it holds no results).
  const VisitScheduler::Counters counters = schedule_.counters();
  const TraceSummary summary = *summary_;
  const Clock::time_point start = Clock::now();
  Status s = db_.env().Update([&](WriteTransaction& txn) -> Status {
    schedule_.Restore(counters);
    *summary_ = summary;
    uint64_t photons = 0;
    int room = int(first_room);
    for (uint32_t visits = 0; visits < kGroupVisits && photons < kGroupPhotons;) {
      const std::vector<uint32_t> batch =
          schedule_.PickBatch(uint32_t(room), kGroupVisits - visits, kGroupPhotons - photons);
      for (uint32_t r : batch) photons += schedule_.Work(r);
      if (batch.size() == 1) {
        CELLAR_RETURN_IF_ERROR(VisitRoom(batch[0], &txn));
      } else {
        CELLAR_RETURN_IF_ERROR(VisitBatch(batch, txn));
      }
      visits += uint32_t(batch.size());
      room = schedule_.PickRoom();
      if (room < 0 || schedule_.Work(uint32_t(room)) >= kSmallVisitPhotons) break;
    }
    return Status::OK();
  });
  if (s.ok()) summary_->commits++;
  // The visits counted their own time; the commit's time is the rest.
  const double group_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  summary_->commit_seconds +=
      std::max(0.0, group_seconds - (summary_->load_seconds - summary.load_seconds) -
                        (summary_->accel_seconds - summary.accel_seconds) -
                        (summary_->propagate_seconds - summary.propagate_seconds) -
                        (summary_->commit_seconds - summary.commit_seconds));
  return s;
}

void Tracer::TrimHeapIfGrown() {
  // Rooms evicted from the cache in a different order than they were loaded leave free memory
  // scattered through the allocator's heaps, which it keeps resident. Handing it back costs page
  // faults, so only when the process has grown by kTrimGrowthBytes since the last time. Without a
  // cache the heap's blocks are reused visit after visit, and a trim would only split its huge
  // pages (engine/process_memory.h). The trace's summary counts the trims and its peak RssAnon
  // (docs/design-measurements.md, "What was tried and did not pay").
  if (options_.cache_bytes == 0) return;
  const uint64_t anon = ReadProcessMemory().anon_bytes;
  if (anon < anon_after_trim_ + kTrimGrowthBytes) return;
  malloc_trim(0);
  anon_after_trim_ = ReadProcessMemory().anon_bytes;
  summary_->heap_trims++;
}

void Tracer::ReportProgress(bool final_line) {
  if (!progress_.Due(final_line)) return;
  auto now = Clock::now();
  const uint64_t left = schedule_.UnemittedPhotons();
  const uint32_t rooms_with_work = schedule_.RoomsWithWork();
  double secs = std::chrono::duration<double>(now - start_).count();
  double rate = secs > 0 ? double(summary_->impacts) / secs : 0;
  // What is left is every photon still to emit or waiting at a portal, and the crossings they
  // will make: each photon traced so far sent `crossings` photons through a portal on average,
  // so the work left is (unemitted + waiting) (1 + c + c^2 + ...) photon traces, at the rate of
  // the traces so far. Emission alone would say nothing is left once every light has emitted,
  // while photons still travel between rooms.
  uint64_t waiting = 0;
  for (uint32_t r = 0; r < room_count_; ++r) waiting += schedule_.pending(r);
  const double crossings =
      traced_photons_ > 0
          ? std::min(0.9, double(summary_->portal_crossings) / double(traced_photons_))
          : 0.0;
  const double traces_left = double(left + waiting) / (1.0 - crossings);
  double eta = traced_photons_ > 0 && secs > 0 ? traces_left / (double(traced_photons_) / secs) : 0;
  char line[160];
  std::snprintf(line, sizeof(line),
                "%llu visits, %u/%u rooms with work, %.1f%% emitted, %.2fM impacts/s, %s",
                (unsigned long long)summary_->room_visits, rooms_with_work, room_count_,
                total_paths_ ? 100.0 * double(total_paths_ - left) / double(total_paths_) : 100.0,
                rate / 1e6, FormatTimeLeft(final_line ? 0 : eta).c_str());
  progress_.Show(line, final_line);
}

Status Tracer::Run() {
  start_ = Clock::now();
  CELLAR_RETURN_IF_ERROR(PrepareRun());
  CELLAR_RETURN_IF_ERROR(RayDevice::Create(&device_));
  const int concurrency = tbb::task_arena::automatic;  // a copy: the constant has no definition
  arena_ = std::make_unique<tbb::task_arena>(options_.threads > 0 ? options_.threads : concurrency);
  CELLAR_RETURN_IF_ERROR(LoadWork());
  validated_.Reserve(room_count_);
  {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&rt));
    LightRayProgress rays;
    Status s = ReadLightRayProgress(rt, t_, &rays);
    if (!s.ok() && !s.IsNotFound()) return s;
    const bool rays_left = s.ok() && rays.next_room < room_count_;
    summary_->already_complete = schedule_.PickRoom() < 0 && !rays_left;
  }
  for (int room; (room = schedule_.PickRoom()) >= 0;) {
    if (schedule_.Work(uint32_t(room)) < kSmallVisitPhotons) {
      CELLAR_RETURN_IF_ERROR(VisitSmallRooms(uint32_t(room)));
    } else {
      CELLAR_RETURN_IF_ERROR(VisitRoom(uint32_t(room), nullptr));
    }
    peak_.Sample();
    TrimHeapIfGrown();
    ReportProgress(false);
  }
  {
    const Clock::time_point wait = Clock::now();
    CELLAR_RETURN_IF_ERROR(FinishWrite());
    summary_->commit_seconds += std::chrono::duration<double>(Clock::now() - wait).count();
  }
  ReportProgress(true);
  // Light visibility by rays, once every photon is stored (the pass reads only rooms).
  {
    LightRayOptions lo;
    lo.seed = config_.seed;
    lo.accel = options_.accel;
    // The pass takes minutes on the largest towers (Tower_100: 1'04"): a line of its own, the
    // time left from the rate since its first batch (a resumed pass starts past room 0).
    Clock::time_point first_time;
    uint32_t first_done = 0;
    bool first_batch = true;
    lo.progress = [&](uint32_t done, uint32_t rooms) {
      if (first_batch) {
        first_time = Clock::now(), first_done = done, first_batch = false;
        return;
      }
      if (done >= rooms || !progress_.Due(false)) return;  // the summary follows the last
      const double secs = std::chrono::duration<double>(Clock::now() - first_time).count();
      const double eta =
          done > first_done ? secs * double(rooms - done) / double(done - first_done) : -1;
      char line[120];
      std::snprintf(line, sizeof(line), "light rays: source room %u of %u, %s", done, rooms,
                    FormatTimeLeft(eta).c_str());
      progress_.Show(line, false);
    };
    LightRaySummary ls;
    Status s;
    arena_->execute([&] { s = RunLightRayPass(db_, lo, &ls, &validated_); });
    CELLAR_RETURN_IF_ERROR(s);
    summary_->light_rays = ls.rays;
    summary_->light_ray_loads = ls.room_loads;
    summary_->light_ray_pairs = ls.pairs_found;
    summary_->light_ray_pairs_added = ls.pairs_added;
    summary_->light_ray_seconds = ls.seconds;
  }
  summary_->seconds = std::chrono::duration<double>(Clock::now() - start_).count();
  summary_->peak_anon_bytes = peak_.anon_bytes;
  summary_->peak_file_bytes = peak_.file_bytes;
  return Status::OK();
}

}  // namespace

Status TraceBuilding(BuildingDb& db, const TraceOptions& options, TraceSummary* summary) {
  *summary = TraceSummary();
  if (db.env().read_only()) return Status::InvalidArgument(db.path() + ": opened read-only");
  Tracer tracer(db, options, summary);
  return tracer.Run();
}

}  // namespace cellar
