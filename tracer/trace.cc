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
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "accel/room_accel.h"
#include "accel/room_cache.h"
#include "engine/process_memory.h"
#include "tracer/plan.h"
#include "tracer/portal_queue.h"
#include "tracer/propagate.h"

namespace cellar {
namespace {

using Clock = std::chrono::steady_clock;

// Photons per parallel work item. Fixed (not derived from the thread count) so that the merged
// output is the same for any number of threads.
constexpr uint32_t kChunkPhotons = 512;
// A buffer of chunk results of more chunks than this (about 130,000 photons) is freed once its
// visit is written, so that a large visit's memory does not stay with the process.
constexpr size_t kKeptResultChunks = 256;
// Impacts per impact record: 1.5 MB, well inside LMDB's overflow pages (8-byte aligned).
constexpr size_t kImpactBlockPhotons = 65536;

// The scheduler's cost model of a visit, in seconds on the 2-core development machine (the
// trace summary's split on Octagon: about 2.4 ms of commit per visit, Embree building about 7.7
// M triangles/s from rooms of about 21 decoded bytes per triangle, 0.4 us per photon traced).
// Only the ratios matter.
constexpr double kVisitSeconds = 3e-3;
constexpr double kLoadSecondsPerByte = 6e-9;
constexpr double kPhotonSeconds = 0.4e-6;

// A visit of fewer photons than this costs less to trace than to commit (about 1.5 ms): such
// visits, which make most of the tail of a trace (photons bouncing between rooms, a few at a
// time), are grouped into one transaction, up to kGroupVisits visits or kGroupPhotons photons.
// The group holds the same records the visits would have committed one by one; a crash loses
// the whole group, which the resumed run redoes identically.
constexpr uint64_t kSmallVisitPhotons = 4096;
constexpr uint32_t kGroupVisits = 64;
constexpr uint64_t kGroupPhotons = 65536;

// The choice of Embree builder per visit (ChooseBvhBuild), from bench_tracer on the Tower's
// typical room (57,236 triangles) and Octagon's largest (451,598), 2-core machine, with the BVH
// over quads (accel/room_accel.cc): the fast builder saves 43 to 48 ns of build per triangle and
// costs 67 to 164 ns more per impact traced on two threads (BM_BuildBvh, BM_RawEmbree against
// BM_RawEmbreeFastBuild, medians of 5). It pays below about 0.26 (Octagon) to 0.72 (Tower)
// impacts per triangle; a path stores about 3 impacts (2.9 to 3.3 on the presets). Octagon
// traced in the same time with 0.5 and with 0.8 (the bound when the BVH was over triangles,
// whose builds cost about twice as much).
constexpr double kFastBuildImpactsPerTriangle = 0.5;
constexpr double kImpactsPerPhoton = 3.0;

BvhBuild ChooseBvhBuild(uint64_t photons, size_t triangles) {
  return kImpactsPerPhoton * double(photons) < kFastBuildImpactsPerTriangle * double(triangles)
             ? BvhBuild::kFastBuild
             : BvhBuild::kFastTraversal;
}

// With `--accel embree`, a visit of so few photons that even Embree's fast builder costs more
// than tracing them through the room's stored uniform grid reads the grid instead (a grid is
// decoded, never built; its rays are about twice as slow): the tail of a trace is made of such
// visits, a few photons bouncing between rooms, each of which used to pay a whole BVH build.
// Measured on Tower with 4 floors at 2,200 photons per light (1,759 visits, 1,017 of them under
// the bound at 0.1): 0.05, 0.1 and 0.15 took 6% less time than no grid, 0.3 2% (the grid's slow
// rays); Octagon and Z-Building were unchanged within the machine's noise. That was with the BVH
// over triangles. Over quads, whose fast build costs about 40% less, 0.1, 0.03 and 0 (no
// grid) traced in the same times on Tower with 4 floors (7.9 to 9.0 s) and Z-Building (0.62 to
// 0.67 s), alternating runs.
constexpr double kGridImpactsPerTriangle = 0.1;

// How a visit casts its rays: a grid, or an Embree BVH and its builder.
struct VisitAccel {
  AccelKind kind = AccelKind::kEmbree;
  BvhBuild build = BvhBuild::kFastTraversal;
  bool operator==(const VisitAccel&) const = default;
};

// A pure function of the visit's photons and the durable state (the option, whether the room
// has a grid), so that a resumed run casts every ray through the same structure.
VisitAccel ChooseVisitAccel(AccelKind option, bool has_grid, uint64_t photons, size_t triangles) {
  if (option == AccelKind::kGrid) return {AccelKind::kGrid, BvhBuild::kFastTraversal};
  if (has_grid &&
      kImpactsPerPhoton * double(photons) < kGridImpactsPerTriangle * double(triangles)) {
    return {AccelKind::kGrid, BvhBuild::kFastTraversal};
  }
  return {AccelKind::kEmbree, ChooseBvhBuild(photons, triangles)};
}

VisitAccel AccelOf(const LoadedRoomGeometry& g) { return {g.kind, g.build}; }

// See TrimHeapIfGrown.
constexpr uint64_t kTrimGrowthBytes = uint64_t(64) << 20;

// Rooms decoded and built ahead of their visits, on guesses of the scheduler's next picks.
constexpr size_t kPrefetchedRooms = 2;

// Small visits of rooms that share no portal are traced together, one room per task, so that
// the tail of a trace (hundreds of visits of a few photons, each of which decodes its room and
// reads its grid on one thread) keeps every core busy. Such visits cannot feed one another, so a
// batch stores exactly what the same visits one after the other would. At most kBatchRooms
// rooms, chosen among the scheduler's first kMaxPicks picks, and kBatchRoomBytes of decoded
// rooms (the batch's rooms and structures are in memory together). On Tower with 4 floors at
// 2,200 photons per light, when every batch faulted its memory in page by page: 8 rooms and
// 8 MiB 8.15 to 8.28 s, 4 rooms 8.37 to 8.95 s, 16 rooms and 16 MiB 9.68 to 10.44 s. Since the
// heap keeps its pages (engine/process_memory.h), 16 rooms and 16 MiB against 8 and 8 MiB:
// 9.24 / 8.85 / 8.52 s against 9.36 / 9.16 / 9.28 s, Octagon 5.00 / 4.96 / 4.87 s against
// 5.15 / 5.01 / 4.89 s, Z-Building unchanged, 30 to 38 MiB more RssAnon (alternating runs).
constexpr size_t kMaxPicks = 16;
constexpr size_t kBatchRooms = 16;
constexpr uint64_t kBatchRoomBytes = uint64_t(16) << 20;

// One parallel work item of a visit: either a run of a light's photons or a run of pending ones.
struct WorkChunk {
  bool emission;
  uint32_t light_index;          // emission
  uint32_t first, count;         // emission
  const PendingPhoton* pending;  // pending: points into the map (valid while the read txn lives)
  size_t pending_count;
};

// What a visit traces and what it read, gathered before any photon moves. Pending photons are
// views into the transaction's pages (valid until its next write), or copies of blocks that were
// not aligned.
struct VisitPlan {
  EmissionProgress progress;  // as it will be after this visit's emission
  std::vector<VisibleLight> visible;
  std::vector<WorkChunk> chunks;
  std::vector<uint64_t> consumed_seqs;  // pending blocks to delete
  std::deque<std::vector<PendingPhoton>> misaligned;
  RoomStats delta;  // photons in, per neighbour
  uint64_t emitted_now = 0;
  uint64_t consumed_photons = 0;
  uint64_t photons() const { return emitted_now + consumed_photons; }
};

// Everything a visit writes, owned, so that its transaction can run on the writer thread while
// the next visit traces. `results` is the buffer of chunk results the visit filled; it stays
// untouched until the write is done.
struct VisitWrite {
  uint32_t room = 0;
  uint64_t photons = 0;                 // traced by the visit: emitted + consumed
  uint64_t emitted = 0;                 // from the room's lights
  uint64_t consumed = 0;                // from its pending blocks
  std::vector<uint64_t> consumed_seqs;  // pending blocks of `room` to delete
  const std::vector<ChunkResult>* results = nullptr;
  size_t chunk_count = 0;
  uint64_t impacts = 0;
  std::vector<PendingPhotonBlock> blocks;  // for the neighbours
  RoomStats delta;
  bool write_progress = false;  // the room has lights
  EmissionProgress progress;
  // Lights that reached a neighbour unreflected, by neighbour: (neighbour, light as seen from it).
  std::vector<std::pair<uint32_t, VisibleLight>> visibility;

  // Whether a visit of `other` reads anything this write changes (its pending blocks, emission
  // progress or light visibility).
  bool Touches(uint32_t other) const {
    if (other == room) return true;
    for (const PendingPhotonBlock& b : blocks) {
      if (b.room == other) return true;
    }
    for (const auto& v : visibility) {
      if (v.first == other) return true;
    }
    return false;
  }
};

// One room decoded and its BVH built by a task of the tracer's arena while the scheduler's
// thread goes on: with the propagation of the visit before it, or with that visit's commit. The
// task is one more item of work for the arena's threads, so it never takes a core from the
// propagation's chunks beyond its own share. Start and Take are called from one thread. The task
// works on a copy of the room's record and never begins a transaction, so a thread holding one
// may wait for it (Take).
class RoomPrefetch {
 public:
  RoomPrefetch() = default;
  RoomPrefetch(const RoomPrefetch&) = delete;
  RoomPrefetch& operator=(const RoomPrefetch&) = delete;
  ~RoomPrefetch() { Wait(); }

  bool active() const { return arena_ != nullptr; }
  uint32_t room() const { return room_; }

  // REQUIRES: !active(). Decodes `stored` on `arena` and, when a visit of `photons` photons
  // would build a BVH (ChooseVisitAccel), builds it; a room whose visit reads its grid is handed
  // over decoded, without `accel`: the grid is read through the visit's transaction.
  void Start(tbb::task_arena* arena, RayDevice* device, ValidatedRooms* validated, uint32_t room,
             std::shared_ptr<const StoredRoom> stored, uint64_t photons, bool has_grid) {
    arena_ = arena;
    room_ = room;
    loaded_ = std::make_shared<LoadedRoomGeometry>();
    status_ = Status::OK();
    arena->execute([&] {
      group_.run([this, device, validated, stored, photons, has_grid] {
        status_ = DecodeStoredRoom(*stored, &loaded_->room, validated, &loaded_->record_checksum);
        if (!status_.ok()) return;
        const VisitAccel want =
            ChooseVisitAccel(AccelKind::kEmbree, has_grid, photons, loaded_->room.triangles.size());
        loaded_->kind = want.kind;
        loaded_->build = want.build;
        if (want.kind != AccelKind::kEmbree) return;
        status_ =
            EmbreeRoomAccel::BuildSharing(*device, &loaded_->room, &loaded_->accel, want.build);
      });
    });
  }

  // Waits for the task and hands over its room (null when it failed); inactive afterwards.
  Status Take(std::shared_ptr<LoadedRoomGeometry>* out) {
    Wait();
    Status s = std::move(status_);
    *out = s.ok() ? std::move(loaded_) : nullptr;
    loaded_.reset();
    return s;
  }

 private:
  void Wait() {
    if (arena_ == nullptr) return;
    arena_->execute([&] { group_.wait(); });
    arena_ = nullptr;
  }

  tbb::task_arena* arena_ = nullptr;  // non-null while a task was started and not taken
  tbb::task_group group_;
  uint32_t room_ = 0;
  std::shared_ptr<LoadedRoomGeometry> loaded_;
  Status status_;
};

// The thread that commits the visits' write transactions, one at a time, started once per run:
// a thread per commit cost a clone, its stack and its start-up at every visit (1,759 on Tower with
// 4 floors at 2,200 photons per light, 22,000 on Tower_040). Start and Wait are called from one
// thread, alternately.
class CommitThread {
 public:
  CommitThread() : thread_([this] { Loop(); }) {}
  CommitThread(const CommitThread&) = delete;
  CommitThread& operator=(const CommitThread&) = delete;
  // Finishes the job in flight, if any, then stops the thread.
  ~CommitThread() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  bool busy() const { return busy_; }
  // REQUIRES: !busy().
  void Start(std::function<Status()> job) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      job_ = std::move(job);
      done_ = false;
    }
    busy_ = true;
    cv_.notify_all();
  }
  // Waits for the job started last and returns its outcome. REQUIRES: busy(), and the calling
  // thread holds no transaction (the job may have to grow the map, which waits for every
  // transaction of the process: CheckNoTransactionHeld).
  Status Wait() {
    CheckNoTransactionHeld("the commit of the visit in flight");
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return done_; });
    busy_ = false;
    return std::move(result_);
  }

 private:
  void Loop() {
    std::unique_lock<std::mutex> lock(mu_);
    for (;;) {
      cv_.wait(lock, [&] { return job_ != nullptr || stop_; });
      if (job_ == nullptr) return;  // stopped, nothing left to do
      std::function<Status()> job = std::move(job_);
      job_ = nullptr;
      lock.unlock();
      Status s = job();
      lock.lock();
      result_ = std::move(s);
      done_ = true;
      cv_.notify_all();
    }
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::function<Status()> job_;  // guarded by mu_
  Status result_;                // guarded by mu_
  bool done_ = false;            // guarded by mu_
  bool stop_ = false;            // guarded by mu_
  bool busy_ = false;            // the caller's thread only
  std::thread thread_;           // last: starts after the members above exist
};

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
  Status LoadWork();
  // One visit of `room`: alone (its own read transaction and commit) or as part of `group`, a
  // write transaction that holds several small visits and is committed by the caller.
  Status VisitRoom(uint32_t room, WriteTransaction* group);
  // Visits rooms while the scheduler keeps picking small ones, all in one transaction.
  Status VisitSmallRooms(uint32_t first_room);
  // `first_room` (the scheduler's pick) and the small visits that may share its batch: among the
  // next picks, rooms with no portal to a room already in it, within the batch bounds and
  // `max_visits` and `max_photons`.
  std::vector<uint32_t> PickBatch(uint32_t first_room, uint32_t max_visits,
                                  uint64_t max_photons) const;
  // The visits of `rooms` (two or more, no two of them neighbours) in `group`: read in turn,
  // decoded, built and traced together (a task per room), written in turn.
  Status VisitBatch(const std::vector<uint32_t>& rooms, WriteTransaction& group);
  // Reads what a visit of `id` traces (its lights' next photons, its pending blocks, at most
  // max_photons_per_visit) and what it needs to write (emission progress, lights seen).
  Status PlanVisit(const Transaction& txn, uint32_t id, VisitPlan* plan);
  // The visit's results merged in chunk order into what it writes (w.results left unset); the
  // outgoing photons go through the portal queue into blocks for the neighbours.
  VisitWrite MergeVisit(uint32_t id, const Room& room, VisitPlan&& plan,
                        const std::vector<ChunkResult>& results, bool from_disk);
  // Rooms that share a portal (from the facts records; empty for a database without them, whose
  // small visits then go one at a time).
  bool Adjacent(uint32_t a, uint32_t b) const;
  // The scheduler's view after the visit `w` (its work done, its neighbours' work added).
  void ApplyToSchedule(const VisitWrite& w);
  // Adds a visit to the run's summary.
  void CountVisit(const RoomStats& delta, bool from_disk);
  RoomContext ContextOf(const Room& room, const RoomAccel& accel) const;
  // Traces one chunk of a visit into *out (cleared first).
  void TraceChunk(const RoomContext& ctx, const WorkChunk& w, ChunkResult* out) const;
  uint64_t Work(uint32_t room) const { return pending_[room] + unemitted_[room]; }
  uint64_t MaxVisitPhotons() const { return std::max<uint64_t>(options_.max_photons_per_visit, 1); }
  // The photons a visit of `room` would trace now.
  uint64_t VisitPhotons(uint32_t room) const { return std::min(Work(room), MaxVisitPhotons()); }
  // At least the photons PlanVisit will take for `room`, known before reading anything: it takes
  // whole pending blocks, so the last one may pass VisitPhotons by less than a block.
  uint64_t MaxPlannedPhotons(uint32_t room) const {
    return VisitPhotons(room) + (pending_[room] > 0 ? largest_pending_block_ : 0);
  }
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
  // The visit's transaction body: deletes the consumed pending blocks, writes the impact blocks,
  // the neighbours' pending blocks, the room's statistics, emission progress and the neighbours'
  // light visibility.
  Status WriteVisit(WriteTransaction& txn, const VisitWrite& w);
  // Commits `w` on the writer thread, after the write before it has ended.
  Status StartWrite(VisitWrite&& w);
  // Waits for the write in flight, if any; its error, if it failed.
  Status FinishWrite();
  // Returns the allocator's free memory to the system when the process has grown.
  void TrimHeapIfGrown();
  uint64_t anon_after_trim_ = 0;
  // The room to visit next, or -1 when no work is left.
  int PickRoom() const {
    int pick = -1;
    PickRooms(0, 0, &pick, 1);
    return pick;
  }
  // The scheduler's next `k` (at most kMaxPicks) picks, best first, into picks[0..k) (-1
  // past the rooms with work), with `taken` photons of `room`'s work counted as done and as if
  // no visit sent photons to the others: the guess, made while a visit of `room` is under way,
  // of the visits after it.
  void PickRooms(uint32_t room, uint64_t taken, int* picks, size_t k) const;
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
  std::vector<uint64_t> pending_;       // photons waiting in pending blocks, per room
  uint64_t largest_pending_block_ = 0;  // photons of the largest pending block seen this run
  std::vector<uint64_t> unemitted_;     // photons not yet emitted by the room's lights
  std::vector<uint32_t> room_bytes_;    // payload size of each room record (the cost of a load)
  std::vector<bool> has_grid_;          // the room has a stored grid (and it has not failed)
  std::vector<std::vector<uint32_t>> neighbours_;  // per room, through its portals (facts)
  uint64_t total_paths_ = 0;                       // photons_per_light * lights
  uint64_t done_paths_at_start_ = 0;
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
  Clock::time_point last_progress_;
  bool tty_ = false;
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
    for (auto [room, lights] : lit_rooms) {
      EmissionProgress e;
      e.emitted.assign(lights, 0);
      CELLAR_RETURN_IF_ERROR(WriteEmissionProgress(txn, t_, room, e));
    }
    return Status::OK();
  });
}

Status Tracer::LoadWork() {
  pending_.assign(room_count_, 0);
  unemitted_.assign(room_count_, 0);
  total_paths_ = 0;
  ReadTransaction rt;
  CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&rt));
  for (uint32_t r = 0; r < room_count_; ++r) {
    EmissionProgress e;
    CELLAR_RETURN_IF_ERROR(ReadEmissionProgress(rt, t_, r, &e));
    for (uint32_t emitted : e.emitted) {
      unemitted_[r] += config_.photons_per_light - std::min(emitted, config_.photons_per_light);
      total_paths_ += config_.photons_per_light;
    }
  }
  // Room sizes: only the record headers are read (the decoded payload's size, which is what a
  // load decodes; the room in memory is larger by 6 bytes a triangle when its indices are u16).
  room_bytes_.assign(room_count_, 0);
  {
    Cursor rc;
    CELLAR_RETURN_IF_ERROR(rt.OpenCursor(t_.rooms, &rc));
    CELLAR_RETURN_IF_ERROR(rc.SeekToFirst());
    for (; rc.Valid();) {
      uint32_t room;
      if (ParseRoomFactsKey(rc.key(), &room)) {  // beside its room record
        CELLAR_RETURN_IF_ERROR(rc.Next());
        continue;
      }
      const std::string where = Transaction::Where(t_.rooms, rc.key());
      if (!ParseRoomKey(rc.key(), &room) || room >= room_count_) {
        return Status::Corruption(where + ": not a room of this building");
      }
      RecordHeader h;
      CELLAR_RETURN_IF_ERROR(DecodeRecordHeader(rc.value().bytes(), kRoomFormat.expect, where, &h));
      room_bytes_[room] = h.raw_size;
      CELLAR_RETURN_IF_ERROR(rc.Next());
    }
  }
  // Which rooms have a stored grid: only the keys are read.
  has_grid_.assign(room_count_, false);
  {
    Cursor gc;
    CELLAR_RETURN_IF_ERROR(rt.OpenCursor(t_.grids, &gc));
    CELLAR_RETURN_IF_ERROR(gc.SeekToFirst());
    for (; gc.Valid();) {
      uint32_t room;
      if (ParseRoomKey(gc.key(), &room) && room < room_count_) has_grid_[room] = true;
      CELLAR_RETURN_IF_ERROR(gc.Next());
    }
  }
  // Which rooms share a portal, from the facts records (a few dozen bytes per room). A database
  // written before facts existed has none: its small visits are not batched.
  neighbours_.assign(room_count_, {});
  for (uint32_t r = 0; r < room_count_; ++r) {
    RoomFacts facts;
    Status s = ReadRoomFacts(rt, t_, r, &facts);
    if (s.IsNotFound()) {
      neighbours_.clear();
      break;
    }
    CELLAR_RETURN_IF_ERROR(s);
    neighbours_[r] = std::move(facts.portal_neighbours);
  }
  // Pending blocks: only their headers are read (the photon count is the payload size / 64).
  Cursor c;
  CELLAR_RETURN_IF_ERROR(rt.OpenCursor(t_.pending, &c));
  CELLAR_RETURN_IF_ERROR(c.SeekToFirst());
  for (; c.Valid();) {
    uint32_t room;
    uint64_t seq;
    const std::string where = Transaction::Where(t_.pending, c.key());
    if (!ParseRoomSeqKey(c.key(), &room, &seq) || room >= room_count_) {
      return Status::Corruption(where + ": not a pending block of a room of this building");
    }
    RecordHeader h;
    CELLAR_RETURN_IF_ERROR(
        DecodeRecordHeader(c.value().bytes(), kPendingBlockFormat.expect, where, &h));
    pending_[room] += h.raw_size / sizeof(PendingPhoton);
    largest_pending_block_ =
        std::max<uint64_t>(largest_pending_block_, h.raw_size / sizeof(PendingPhoton));
    CELLAR_RETURN_IF_ERROR(c.Next());
  }
  c.Close();
  uint64_t left = 0;
  for (uint32_t r = 0; r < room_count_; ++r) left += unemitted_[r];
  done_paths_at_start_ = total_paths_ - left;
  return Status::OK();
}

void Tracer::PickRooms(uint32_t room, uint64_t taken, int* picks, size_t k) const {
  // The room whose visit moves the most photons per second of expected cost: a fixed cost per
  // visit (its commit), loading the room (decoding and building its BVH, in proportion to its
  // size), and tracing its photons. A large room with a few photons waiting is left until its
  // neighbours have sent it more, or nothing better is left. The choice depends only on the
  // durable state (work per room, room sizes), so a resumed run makes the same choices as an
  // uninterrupted one. Of equal rates the lowest room number comes first.
  k = std::min(k, kMaxPicks);
  std::fill(picks, picks + k, -1);
  double rates[kMaxPicks] = {};
  for (uint32_t r = 0; r < room_count_; ++r) {
    const uint64_t w = Work(r) - (r == room ? taken : 0);
    if (w == 0) continue;
    const double cost =
        kVisitSeconds + kLoadSecondsPerByte * double(room_bytes_[r]) + kPhotonSeconds * double(w);
    const double rate = double(w) / cost;
    size_t at = k;
    while (at > 0 && (picks[at - 1] < 0 || rate > rates[at - 1])) --at;
    if (at == k) continue;
    for (size_t j = k - 1; j > at; --j) {
      picks[j] = picks[j - 1];
      rates[j] = rates[j - 1];
    }
    picks[at] = int(r);
    rates[at] = rate;
  }
}

// A room's emission progress must list one count per light.
Status CheckEmissionProgress(uint32_t id, const EmissionProgress& progress, const Room& room) {
  if (progress.emitted.size() != room.lights.size()) {
    return Status::Corruption("run key emit/" + std::to_string(id) + ": emission progress for " +
                              std::to_string(progress.emitted.size()) + " lights, room has " +
                              std::to_string(room.lights.size()));
  }
  return Status::OK();
}

RoomContext Tracer::ContextOf(const Room& room, const RoomAccel& accel) const {
  RoomContext ctx;
  ctx.room = &room;
  ctx.accel = &accel;
  ctx.seed = config_.seed;
  ctx.max_bounces = config_.max_bounces;
  ctx.has_mirrors = RoomHasMirrors(room);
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

Status Tracer::PlanVisit(const Transaction& rt, uint32_t id, VisitPlan* plan) {
  CELLAR_RETURN_IF_ERROR(ReadEmissionProgress(rt, t_, id, &plan->progress));
  CELLAR_RETURN_IF_ERROR(ReadLightVisibility(rt, t_, id, &plan->visible));
  // This visit's photons, bounded by max_photons_per_visit: lights first, then pending blocks in
  // key order.
  uint64_t budget = std::max<uint64_t>(options_.max_photons_per_visit, 1);
  EmissionProgress& progress = plan->progress;
  for (uint32_t l = 0; l < progress.emitted.size() && budget > 0; ++l) {
    uint32_t done = progress.emitted[l];
    uint32_t take = uint32_t(std::min<uint64_t>(config_.photons_per_light - done, budget));
    for (uint32_t first = done; first < done + take; first += kChunkPhotons) {
      uint32_t n = std::min(kChunkPhotons, done + take - first);
      plan->chunks.push_back(WorkChunk{true, l, first, n, nullptr, 0});
    }
    progress.emitted[l] = done + take;
    budget -= take;
    plan->emitted_now += take;
  }
  return ForEachRoomBlock(
      rt, t_.pending, id, [&](uint64_t seq, ByteView value, const std::string& where) -> Status {
        if (budget == 0) return Status::OK();
        plan->misaligned.emplace_back();
        MappedArray<PendingPhoton> block;
        CELLAR_RETURN_IF_ERROR(
            DecodeBlock(value, kPendingBlockFormat, where, &plan->misaligned.back(), &block));
        plan->consumed_seqs.push_back(seq);
        for (size_t first = 0; first < block.size(); first += kChunkPhotons) {
          size_t n = std::min<size_t>(kChunkPhotons, block.size() - first);
          plan->chunks.push_back(WorkChunk{false, 0, 0, 0, block.data() + first, n});
        }
        for (const PendingPhoton& p : block) plan->delta.Neighbour(p.from_room).photons_in++;
        plan->consumed_photons += block.size();
        budget -= std::min<uint64_t>(budget, block.size());
        return Status::OK();
      });
}

VisitWrite Tracer::MergeVisit(uint32_t id, const Room& room, VisitPlan&& plan,
                              const std::vector<ChunkResult>& results, bool from_disk) {
  RoomStats delta = std::move(plan.delta);
  delta.loads = 1;
  delta.disk_loads = from_disk ? 1 : 0;
  uint64_t visit_impacts = 0;
  std::vector<std::pair<uint32_t, uint32_t>> new_visibility;  // (neighbour, light id)
  for (size_t i = 0; i < plan.chunks.size(); ++i) {
    const ChunkResult& r = results[i];
    const ChunkCounters& c = r.counters;
    delta.emitted_paths += c.emitted;
    delta.photons_in += c.entered;
    delta.photons_out += c.portal_out;
    delta.impacts += c.impacts;
    summary_->caustic_impacts += c.caustic_impacts;
    delta.absorbed_paths += c.absorbed;
    delta.escaped_paths += c.escaped;
    delta.capped_paths += c.capped;
    for (int k = 0; k < 3; ++k) delta.stored_power[k] += c.stored_power[k];
    for (int k = 0; k < kPathHitsHistogramSize; ++k) {
      delta.path_hits_histogram[k] += c.path_hits_histogram[k];
    }
    for (int k = 0; k < kBounceHistogramSize; ++k)
      delta.bounce_histogram[k] += c.bounce_histogram[k];
    visit_impacts += r.impacts.size();
    for (const OutgoingPhoton& o : r.outgoing) {
      queue_.Add(o.to_room, o.photon);
      delta.Neighbour(o.to_room).photons_out++;
      if (o.photon.flags & kPendingPrimary) new_visibility.emplace_back(o.to_room, o.light_id);
    }
  }
  queue_.FlushAll();
  std::sort(new_visibility.begin(), new_visibility.end());
  new_visibility.erase(std::unique(new_visibility.begin(), new_visibility.end()),
                       new_visibility.end());

  // The lights of this room or of rooms seen through it, as records for the neighbours.
  auto find_light = [&](uint32_t light_id, VisibleLight* out) {
    for (const Light& l : room.lights) {
      if (l.id == light_id) {
        *out = VisibleLight{id, room.origin, l};
        return true;
      }
    }
    for (const VisibleLight& v : plan.visible) {
      if (v.light.id == light_id) {
        *out = v;
        return true;
      }
    }
    return false;
  };

  VisitWrite w;
  w.room = id;
  w.photons = plan.photons();
  w.emitted = plan.emitted_now;
  w.consumed = plan.consumed_photons;
  w.consumed_seqs = std::move(plan.consumed_seqs);
  w.chunk_count = plan.chunks.size();
  w.impacts = visit_impacts;
  w.blocks = std::move(queue_.finished());
  queue_.finished().clear();
  w.delta = std::move(delta);
  w.write_progress = !room.lights.empty();
  w.progress = std::move(plan.progress);
  for (const auto& [neighbour, light_id] : new_visibility) {
    VisibleLight v;
    if (find_light(light_id, &v)) w.visibility.emplace_back(neighbour, v);
  }
  return w;
}

void Tracer::ApplyToSchedule(const VisitWrite& w) {
  unemitted_[w.room] -= w.emitted;
  pending_[w.room] -= w.consumed;
  for (const PendingPhotonBlock& b : w.blocks) {
    pending_[b.room] += b.photons.size();
    largest_pending_block_ = std::max<uint64_t>(largest_pending_block_, b.photons.size());
  }
}

void Tracer::CountVisit(const RoomStats& delta, bool from_disk) {
  summary_->room_visits++;
  summary_->room_loads += from_disk ? 1 : 0;
  summary_->emitted_paths += delta.emitted_paths;
  summary_->impacts += delta.impacts;
  summary_->portal_crossings += delta.photons_out;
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
    return ChooseVisitAccel(options_.accel, has_grid_[id], VisitPhotons(id), room.triangles.size());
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
    if (writer_.busy() && (in_flight_.Touches(id) ||
                           in_flight_.photons + MaxPlannedPhotons(id) > MaxVisitPhotons())) {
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
    PickRooms(id, plan.photons(), guesses.data(), guesses.size());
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

Status Tracer::WriteVisit(WriteTransaction& txn, const VisitWrite& w) {
  const uint32_t id = w.room;
  for (uint64_t seq : w.consumed_seqs) {
    CELLAR_RETURN_IF_ERROR(txn.Delete(t_.pending, RoomSeqKey(id, seq)));
  }
  // The impacts go out in blocks of kImpactBlockPhotons, the chunks' impacts concatenated in
  // chunk order, staged one block at a time.
  uint64_t seq;
  CELLAR_RETURN_IF_ERROR(NextBlockSequence(txn, t_.impacts, id, &seq));
  const ImpactBlockCoding impact_coding{config_.impact_layout, config_.impact_codec};
  staged_impacts_.clear();
  staged_impacts_.reserve(std::min<uint64_t>(kImpactBlockPhotons, w.impacts));
  for (size_t i = 0; i < w.chunk_count; ++i) {
    const std::vector<PhotonImpact>& impacts = (*w.results)[i].impacts;
    for (size_t first = 0; first < impacts.size();) {
      const size_t n =
          std::min(impacts.size() - first, kImpactBlockPhotons - staged_impacts_.size());
      staged_impacts_.insert(staged_impacts_.end(), impacts.begin() + ptrdiff_t(first),
                             impacts.begin() + ptrdiff_t(first + n));
      first += n;
      if (staged_impacts_.size() == kImpactBlockPhotons) {
        CELLAR_RETURN_IF_ERROR(WriteImpactBlock(txn, t_, id, seq++, staged_impacts_.data(),
                                                staged_impacts_.size(), impact_coding));
        staged_impacts_.clear();
      }
    }
  }
  if (!staged_impacts_.empty()) {
    CELLAR_RETURN_IF_ERROR(WriteImpactBlock(txn, t_, id, seq++, staged_impacts_.data(),
                                            staged_impacts_.size(), impact_coding));
  }
  // Maps a preview built from the trace so far no longer hold all the room's photons.
  if (w.impacts > 0) CELLAR_RETURN_IF_ERROR(DeletePhotonMaps(txn, t_, id));
  // Pending blocks for the neighbours: each room's sequence numbers continue from its last.
  std::vector<std::pair<uint32_t, uint64_t>> next_seqs;  // (room, next seq), few per visit
  for (const PendingPhotonBlock& b : w.blocks) {
    auto it = std::find_if(next_seqs.begin(), next_seqs.end(),
                           [&](const auto& e) { return e.first == b.room; });
    if (it == next_seqs.end()) {
      uint64_t first;
      CELLAR_RETURN_IF_ERROR(NextBlockSequence(txn, t_.pending, b.room, &first));
      it = next_seqs.emplace(next_seqs.end(), b.room, first);
    }
    CELLAR_RETURN_IF_ERROR(
        WritePendingBlock(txn, t_, b.room, it->second++, b.photons.data(), b.photons.size()));
  }
  RoomStats stats;
  CELLAR_RETURN_IF_ERROR(ReadRoomStats(txn, t_, id, &stats));
  stats.Add(w.delta);
  CELLAR_RETURN_IF_ERROR(WriteRoomStats(txn, t_, id, stats));
  if (w.write_progress) CELLAR_RETURN_IF_ERROR(WriteEmissionProgress(txn, t_, id, w.progress));
  // The lights of this room or of rooms seen through it, as records for the neighbours.
  for (size_t i = 0; i < w.visibility.size();) {
    const uint32_t room = w.visibility[i].first;
    std::vector<VisibleLight> list;
    CELLAR_RETURN_IF_ERROR(ReadLightVisibility(txn, t_, room, &list));
    const size_t before = list.size();
    for (; i < w.visibility.size() && w.visibility[i].first == room; ++i) {
      const VisibleLight& v = w.visibility[i].second;
      if (std::none_of(list.begin(), list.end(),
                       [&](const VisibleLight& k) { return k.light.id == v.light.id; })) {
        list.push_back(v);
      }
    }
    if (list.size() != before) {
      std::sort(list.begin(), list.end(), [](const VisibleLight& a, const VisibleLight& b) {
        return a.light.id < b.light.id;
      });
      CELLAR_RETURN_IF_ERROR(WriteLightVisibility(txn, t_, room, list));
    }
  }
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
  const int next = PickRoom();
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
  const std::string key = RoomKey(room);
  *where = Transaction::Where(t_.grids, key);
  Status s = txn.Get(t_.grids, key, record);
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
    want = ChooseVisitAccel(options_.accel, false, VisitPhotons(room), g->room.triangles.size());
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
      p.Start(arena_.get(), device_.get(), &validated_, next, std::move(stored), VisitPhotons(next),
              has_grid_[next]);
      return;
    }
  }
}

bool Tracer::Adjacent(uint32_t a, uint32_t b) const {
  auto lists = [&](uint32_t x, uint32_t y) {
    const std::vector<uint32_t>& n = neighbours_[x];
    return std::find(n.begin(), n.end(), y) != n.end();
  };
  return lists(a, b) || lists(b, a);
}

std::vector<uint32_t> Tracer::PickBatch(uint32_t first_room, uint32_t max_visits,
                                        uint64_t max_photons) const {
  std::vector<uint32_t> batch{first_room};
  if (neighbours_.empty()) return batch;
  // From the durable state only (work, room sizes, portals), like every pick: a resumed run
  // forms the same batches.
  int picks[kMaxPicks];
  PickRooms(0, 0, picks, kMaxPicks);
  uint64_t bytes = room_bytes_[first_room], photons = Work(first_room);
  const size_t most = std::min<size_t>(kBatchRooms, max_visits);
  for (int pick : picks) {
    if (pick < 0 || batch.size() >= most) break;
    const uint32_t r = uint32_t(pick);
    if (r == first_room || Work(r) >= kSmallVisitPhotons || photons + Work(r) > max_photons ||
        bytes + room_bytes_[r] > kBatchRoomBytes) {
      continue;
    }
    if (std::any_of(batch.begin(), batch.end(), [&](uint32_t b) { return Adjacent(b, r); })) {
      continue;
    }
    batch.push_back(r);
    bytes += room_bytes_[r];
    photons += Work(r);
  }
  return batch;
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
    const std::string key = RoomKey(m.id);
    if (m.given == nullptr) {
      Status s = group.Get(t_.rooms, key, &m.room_record);
      if (s.IsNotFound()) {
        return Status::NotFound("room " + std::to_string(m.id) + " does not exist");
      }
      CELLAR_RETURN_IF_ERROR(s);
      m.room_where = Transaction::Where(t_.rooms, key);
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
    VisitAccel want = ChooseVisitAccel(options_.accel, has_grid_[m.id], VisitPhotons(m.id),
                                       room->triangles.size());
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
  const std::vector<uint64_t> pending = pending_, unemitted = unemitted_;
  const TraceSummary summary = *summary_;
  const Clock::time_point start = Clock::now();
  Status s = db_.env().Update([&](WriteTransaction& txn) -> Status {
    pending_ = pending;
    unemitted_ = unemitted;
    *summary_ = summary;
    uint64_t photons = 0;
    int room = int(first_room);
    for (uint32_t visits = 0; visits < kGroupVisits && photons < kGroupPhotons;) {
      const std::vector<uint32_t> batch =
          PickBatch(uint32_t(room), kGroupVisits - visits, kGroupPhotons - photons);
      for (uint32_t r : batch) photons += Work(r);
      if (batch.size() == 1) {
        CELLAR_RETURN_IF_ERROR(VisitRoom(batch[0], &txn));
      } else {
        CELLAR_RETURN_IF_ERROR(VisitBatch(batch, txn));
      }
      visits += uint32_t(batch.size());
      room = PickRoom();
      if (room < 0 || Work(uint32_t(room)) >= kSmallVisitPhotons) break;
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
  // scattered through the allocator's heaps, which it keeps resident: on Octagon that grew the
  // process by about 190 MiB beyond what it held. Handing it back costs page faults, so only
  // when the process has grown by kTrimGrowthBytes since the last time. Without a cache the
  // heap's blocks are reused visit after visit, and a trim would only split its huge pages
  // (engine/process_memory.h): Octagon's trace faulted 28,800 pages with it, 3,700 without.
  if (options_.cache_bytes == 0) return;
  const uint64_t anon = ReadProcessMemory().anon_bytes;
  if (anon < anon_after_trim_ + kTrimGrowthBytes) return;
  malloc_trim(0);
  anon_after_trim_ = ReadProcessMemory().anon_bytes;
  summary_->heap_trims++;
}

void Tracer::ReportProgress(bool final_line) {
  if (!tty_) return;
  auto now = Clock::now();
  if (!final_line && now - last_progress_ < std::chrono::milliseconds(250)) return;
  last_progress_ = now;
  uint64_t left = 0;
  uint32_t rooms_with_work = 0;
  for (uint32_t r = 0; r < room_count_; ++r) {
    left += unemitted_[r];
    rooms_with_work += (unemitted_[r] + pending_[r]) > 0;
  }
  double secs = std::chrono::duration<double>(now - start_).count();
  uint64_t done = total_paths_ - left - done_paths_at_start_;
  double rate = secs > 0 ? double(summary_->impacts) / secs : 0;
  double eta = done > 0 ? secs * double(left) / double(done) : 0;
  std::fprintf(stderr,
               "\rtrace: %llu visits, %u/%u rooms with work, %.1f%% emitted, %.2fM impacts/s, "
               "~%.0fs left   ",
               (unsigned long long)summary_->room_visits, rooms_with_work, room_count_,
               total_paths_ ? 100.0 * double(total_paths_ - left) / double(total_paths_) : 100.0,
               rate / 1e6, eta);
  if (final_line) std::fputc('\n', stderr);
}

Status Tracer::Run() {
  start_ = last_progress_ = Clock::now();
  tty_ = options_.progress && isatty(STDERR_FILENO);
  CELLAR_RETURN_IF_ERROR(PrepareRun());
  CELLAR_RETURN_IF_ERROR(RayDevice::Create(&device_));
  const int concurrency = tbb::task_arena::automatic;  // a copy: the constant has no definition
  arena_ = std::make_unique<tbb::task_arena>(options_.threads > 0 ? options_.threads : concurrency);
  CELLAR_RETURN_IF_ERROR(LoadWork());
  validated_.Reserve(room_count_);
  summary_->already_complete = PickRoom() < 0;
  for (int room; (room = PickRoom()) >= 0;) {
    if (Work(uint32_t(room)) < kSmallVisitPhotons) {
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
