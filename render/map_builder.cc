#include "render/map_builder.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "base/format.h"
#include "base/progress.h"
#include "engine/mutex.h"
#include "engine/read_ahead.h"
#include "render/photon_map.h"

namespace cellar {
namespace {

// Rooms in the pipeline at once (being read or built): with the rooms waiting for the writer
// (below), this bounds the memory of a run to that many rooms' impacts, trees and build scratch
// (kJobBytesPerPhoton).
constexpr size_t kRoomsInFlight = 2;

// Maps built and waiting for the writer thread: the pipeline goes on while a commit waits for the
// disk (every commit of the default sync mode waits for its pages, fdatasync). Up to kWaitingRooms
// rooms whatever their size, and more while they hold at most kWaitingBytes (their photons and
// build scratch), are with the writer, queued or being written.
constexpr size_t kWaitingRooms = 4;
constexpr uint64_t kWaitingBytes = uint64_t(32) << 20;

// Rooms built in allocated memory are streamed into one write transaction until their maps take
// about this many bytes, then it commits. LMDB's cost per commit grows with its list of free
// pages: the first allocation of a run of pages loads the list's oldest records, where the runs too
// short for a map's chunk (what is left of impact blocks shorter than a chunk) pile up, and the
// commit writes them back whole. With one commit per room that cost grows with the square of the
// rooms: on Tower_100 (17,918 rooms) LMDB took most of the maps' time and wrote tens of GB of free
// lists. Without write_map a transaction's pages are allocated memory until it commits, which
// bounds the budget. The file grows by up to one budget more (pages freed by a transaction are
// reused only by later ones), and a killed run loses at most one budget of maps, which the next
// run builds again.
constexpr uint64_t kStreamBytes = uint64_t(64) << 20;

// A job's memory per photon: its impacts, its tree and the build's scratch.
constexpr uint64_t kJobBytesPerPhoton =
    sizeof(PhotonImpact) + sizeof(PhotonNode) + kKdBuildBytesPerPhotonOverInput;

// The largest photon count whose map record stays within the engine's record limit, for a room
// built in allocated memory (a room this large is built in place, whose limit is the raw record's:
// ReservePhotonMap).
constexpr uint64_t kMaxMapPhotons =
    (kMaxRecordRawSize - sizeof(PhotonMapHeader)) / sizeof(PhotonNode);

// The fewest impacts a room built in place has: a smaller map record lives inside an LMDB leaf
// page, without the alignment the nodes need (ReservePhotonMap).
constexpr uint64_t kMinInPlace = 256;

// What the first pass finds in one block: how many of its impacts go to each map, and their
// bounds.
struct BlockCounts {
  uint64_t global = 0, caustic = 0;
  PhotonBounds global_bounds, caustic_bounds;
  Status status;
};

// One room on its way through the pipeline. Jobs are recycled, so their buffers keep their memory
// (and its page tables) from room to room. The scratch belongs to the job, not to a thread: a
// thread that waits inside one build's parallel_invoke may run another room's build meanwhile.
struct RoomJob {
  uint32_t room = 0;
  HugePageBuffer impacts;  // the room's impacts as read: `photons` of them, then `caustic`
  HugePageBuffer trees;    // the global map's tree, then the caustic map's
  size_t photons = 0;      // in the global map: every impact but the caustic ones
  size_t caustic = 0;      // impacts flagged kImpactCausticFlag (when there is a caustic map)
  std::vector<PhotonImpact> caustic_buffer;  // SplitCaustics' few
  PhotonMapHeader header;
  PhotonMapHeader caustic_header;
  HugePageBuffer scratch;
  // What Write counted against the writer's bound when it queued the job; the writer gives back
  // the same amount.
  uint64_t queued_bytes = 0;
  bool replace = false;    // the room has maps that do not match its impacts: they go
  bool from_maps = false;  // rebuilt from its own maps (they consumed its impacts)
  bool in_place = false;   // built by the writer, in its transaction (BuildInPlace)
  // BuildInPlace's first pass, kept for a second run of its transaction (after a map growth:
  // nothing else writes meanwhile, so the blocks are the same).
  std::vector<BlockCounts> in_place_counts;
  bool counted = false;
  uint64_t block_impacts = 0;  // impacts read from the room's blocks (deleted when consuming)

  PhotonImpact* impact_data() { return static_cast<PhotonImpact*>(impacts.data()); }
  const PhotonNode* tree_data() const { return static_cast<const PhotonNode*>(trees.data()); }
  bool empty() const { return photons == 0 && caustic == 0; }
};

// Moves the caustic impacts of job's (kImpactCausticFlag) after the others, keeping the order of
// both, and sets job->photons and job->caustic. The kd-tree build overwrites the kd byte, so the
// maps do not keep the flag: which map a photon is in says it.
void SplitCaustics(RoomJob* job, size_t count) {
  PhotonImpact* p = job->impact_data();
  std::vector<PhotonImpact>& caustic = job->caustic_buffer;
  caustic.clear();
  size_t kept = 0;
  for (size_t i = 0; i < count; ++i) {
    if (p[i].kd_axis & kImpactCausticFlag) {
      caustic.push_back(p[i]);
    } else {
      p[kept++] = p[i];
    }
  }
  if (!caustic.empty()) {
    std::memcpy(p + kept, caustic.data(), caustic.size() * sizeof(PhotonImpact));
  }
  job->photons = kept;
  job->caustic = caustic.size();
}

// Decodes block's impacts (checked) and calls fn(impact) for each; Corruption names the block.
template <typename Fn>
Status ForEachImpact(const ImpactBlockRef& block, ImpactBlockScratch* scratch, Fn&& fn) {
  MappedArray<PhotonImpact> items;
  CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(block.value, block.where, scratch, &items));
  for (size_t i = 0; i < items.size(); ++i) fn(items[i]);
  return Status::OK();
}

// Calls fn(range) over ranges of blocks covering them all in order, the pages of the slice after
// the current one asked for ahead (engine/read_ahead.h: a 6.3 GiB tower mapped with 2.7 GiB of
// memory read 42.8 GB from disk by faults). With `parallel`, a slice is split into ranges run in
// parallel (in the caller's task arena), and fn must be safe to call concurrently.
template <typename Fn>
void ForEachBlockReadAhead(const Transaction& txn, const std::vector<ImpactBlockRef>& blocks,
                           bool parallel, Fn&& fn) {
  ForEachSliceReadAhead(
      txn, blocks.size(), [&](size_t b) { return blocks[b].value; },
      [&](size_t begin, size_t end) {
        if (parallel) {
          tbb::parallel_for(tbb::blocked_range<size_t>(begin, end), fn);
        } else {
          fn(tbb::blocked_range<size_t>(begin, end));
        }
      });
}

// Reads the impacts of `room`'s `blocks` (ListImpactBlocks; `total` of them, CountImpactsInBlocks)
// into *out, reserved once to their number, which is set in *count, checking each block and each
// position. Each block is decoded (in place for raw cellar24) and copied in.
// REQUIRES: txn is a read transaction.
Status GatherImpacts(const Transaction& txn, uint32_t room,
                     const std::vector<ImpactBlockRef>& blocks, uint64_t total, HugePageBuffer* out,
                     size_t* count) {
  *count = 0;
  if (total > kMaxMapPhotons) {
    return Status::InvalidArgument("room " + std::to_string(room) + " has " + Thousands(total) +
                                   " impacts, more than the " + Thousands(kMaxMapPhotons) +
                                   " one photon map record holds");
  }
  PhotonImpact* dest = static_cast<PhotonImpact*>(out->Reserve(total * sizeof(PhotonImpact)));
  size_t filled = 0;
  ImpactBlockScratch scratch;
  Status status;
  ForEachBlockReadAhead(txn, blocks, false, [&](const tbb::blocked_range<size_t>& r) {
    for (size_t b = r.begin(); b != r.end() && status.ok(); ++b) {
      MappedArray<PhotonImpact> items;
      status = DecodeImpactBlock(blocks[b].value, blocks[b].where, &scratch, &items);
      if (!status.ok()) return;
      for (size_t i = 0; i < items.size(); ++i) {
        const float* p = items[i].position;
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
          status = Status::Corruption(blocks[b].where + ": impact " + std::to_string(i) +
                                      " has a non-finite position");
          return;
        }
      }
      if (filled + items.size() > total) {  // a header that lied about its size
        status = Status::Corruption(blocks[b].where +
                                    ": impact block holds more impacts than its header says");
        return;
      }
      if (!items.empty()) {
        std::memcpy(dest + filled, items.data(), items.size() * sizeof(PhotonImpact));
      }
      filled += items.size();
    }
  });
  CELLAR_RETURN_IF_ERROR(status);
  *count = filled;
  return Status::OK();
}

// CountMapPhotons for the map builder: maps of a layout this build does not read (version 1,
// 24-byte nodes, which kept their impact blocks) are refused, with the command that replaces
// them; `--rebuild` replaces them, as maps without photons of their own.
Status MapState(const Transaction& txn, const BuildingTables& t, uint32_t room, bool rebuild,
                const std::string& path, uint64_t* in_maps, bool* has_map, bool* consumed) {
  Status s = CountMapPhotons(txn, t, room, in_maps, has_map, consumed);
  if (s.code() != StatusCode::kVersionMismatch) return s;
  if (!rebuild) {
    return s.WithContext("room " + std::to_string(room) + ": replace its maps with `cellar maps " +
                         path + " --rebuild`");
  }
  *in_maps = 0;
  *has_map = true;
  *consumed = false;
  return Status::OK();
}

// Reads the photons of `room`'s maps (global, then caustic, flagged kImpactCausticFlag) into *out
// as impacts: what a rebuild starts from once the maps have consumed the room's impact blocks.
Status GatherMapPhotons(const Transaction& txn, const BuildingTables& t, uint32_t room,
                        HugePageBuffer* out, size_t* count) {
  *count = 0;
  PhotonMapMemory fallback, caustic_fallback;
  PhotonMapView global, caustic;
  Status s = ReadPhotonMap(txn, t, room, &fallback, &global);
  if (s.IsNotFound()) return Status::OK();
  CELLAR_RETURN_IF_ERROR(s);
  s = ReadCausticMap(txn, t, room, &caustic_fallback, &caustic);
  if (s.IsNotFound()) {
    caustic = PhotonMapView();
  } else {
    CELLAR_RETURN_IF_ERROR(s);
  }
  const size_t total = global.nodes.size() + caustic.nodes.size();
  PhotonImpact* dest = static_cast<PhotonImpact*>(out->Reserve(total * sizeof(PhotonImpact)));
  size_t filled = 0;
  for (const PhotonNode& n : global.nodes) {
    dest[filled] = DecodeNode(global.header.frame, n);
    dest[filled++].kd_axis = kKdLeaf;
  }
  for (const PhotonNode& n : caustic.nodes) {
    dest[filled] = DecodeNode(caustic.header.frame, n);
    dest[filled++].kd_axis = kKdLeaf | kImpactCausticFlag;
  }
  *count = filled;
  return Status::OK();
}

// --- The in-place build ------------------------------------------------------------------------

// The first error of statuses, in block order (the one a serial read would meet first).
Status FirstError(const std::vector<BlockCounts>& counts) {
  for (const BlockCounts& c : counts) {
    if (!c.status.ok()) return c.status;
  }
  return Status::OK();
}

// Builds `room`'s maps in place in txn (see map_builder.h): the blocks are read once to count and
// bound each map's photons, and once per map to encode its photons into its reserved record;
// the parallel parts run in `arena`, isolated, so the writer thread, which holds the transaction,
// runs nothing else meanwhile. Fills job's headers and counts; consuming, deletes the blocks.
Status BuildInPlace(WriteTransaction& txn, const BuildingTables& t, RoomJob* job, bool caustic_map,
                    bool consume, tbb::task_arena& arena) {
  const uint32_t room = job->room;
  std::vector<ImpactBlockRef> blocks;
  CELLAR_RETURN_IF_ERROR(ListImpactBlocks(txn, t, room, &blocks));
  std::vector<BlockCounts>& counts = job->in_place_counts;
  auto in_arena = [&](auto&& fn) {
    arena.execute([&] { tbb::this_task_arena::isolate([&] { fn(); }); });
  };
  if (!job->counted || counts.size() != blocks.size()) {
    counts.assign(blocks.size(), BlockCounts());
    in_arena([&] {
      ForEachBlockReadAhead(txn, blocks, true, [&](const tbb::blocked_range<size_t>& r) {
        ImpactBlockScratch scratch;
        for (size_t b = r.begin(); b != r.end(); ++b) {
          BlockCounts& c = counts[b];
          size_t index = 0;
          bool finite = true;
          size_t first_bad = 0;
          c.status = ForEachImpact(blocks[b], &scratch, [&](const PhotonImpact& p) {
            const float* x = p.position;
            if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2])) {
              if (finite) first_bad = index;
              finite = false;
            } else if (caustic_map && (p.kd_axis & kImpactCausticFlag)) {
              c.caustic++;
              c.caustic_bounds.Add(p);
            } else {
              c.global++;
              c.global_bounds.Add(p);
            }
            ++index;
          });
          if (c.status.ok() && !finite) {
            c.status = Status::Corruption(blocks[b].where + ": impact " +
                                          std::to_string(first_bad) + " has a non-finite position");
          }
        }
      });
    });
    CELLAR_RETURN_IF_ERROR(FirstError(counts));
    job->counted = true;
  }
  uint64_t global = 0, caustic = 0;
  PhotonBounds global_bounds, caustic_bounds;
  for (const BlockCounts& c : counts) {
    global += c.global;
    caustic += c.caustic;
    global_bounds.Merge(c.global_bounds);
    caustic_bounds.Merge(c.caustic_bounds);
  }
  job->block_impacts = global + caustic;

  // One map: reserved, filled from the blocks (viewed again after the reservation), built,
  // framed. Nothing else is written between the reservation and the framing.
  auto build_map = [&](bool caustic_part, uint64_t n, const PhotonBounds& bounds,
                       PhotonMapHeader* header) -> Status {
    *header = PhotonMapHeader();
    header->count = n;
    if (consume) header->flags |= kMapConsumedImpacts;
    if (n == 0) {  // an empty global map beside a caustic one, as the allocated build writes
      return WritePhotonMap(txn, t, room, *header, nullptr);
    }
    header->frame = bounds.Frame();
    if (n < kMinInPlace) {
      // A small map (a big room's few caustic photons) lives inside a leaf page, without the
      // nodes' alignment: built in memory, as the allocated build does.
      CELLAR_RETURN_IF_ERROR(ListImpactBlocks(txn, t, room, &blocks));
      std::vector<PhotonImpact> few;
      ImpactBlockScratch scratch;
      for (const ImpactBlockRef& block : blocks) {
        CELLAR_RETURN_IF_ERROR(ForEachImpact(block, &scratch, [&](const PhotonImpact& p) {
          const bool is_caustic = caustic_map && (p.kd_axis & kImpactCausticFlag);
          if (is_caustic == caustic_part) few.push_back(p);
        }));
      }
      if (few.size() != n) {
        return Status::Corruption("room " + std::to_string(room) +
                                  ": its impact blocks changed during the transaction");
      }
      std::vector<PhotonNode> tree;
      const uint32_t flags = header->flags;
      BuildLeftBalancedKdTree(few, &tree, header);
      header->flags = flags;
      return caustic_part ? WriteCausticMap(txn, t, room, *header, tree.data())
                          : WritePhotonMap(txn, t, room, *header, tree.data());
    }
    ReservedPhotonMap map;
    CELLAR_RETURN_IF_ERROR(ReservePhotonMap(txn, t, room, caustic_part, n, &map));
    CELLAR_RETURN_IF_ERROR(ListImpactBlocks(txn, t, room, &blocks));
    if (blocks.size() != counts.size()) {
      return Status::Corruption("room " + std::to_string(room) +
                                ": its impact blocks changed during the transaction");
    }
    // Block b's photons of this map go to nodes [offset[b], offset[b + 1]).
    std::vector<uint64_t> offset(blocks.size() + 1, 0);
    for (size_t b = 0; b < blocks.size(); ++b) {
      offset[b + 1] = offset[b] + (caustic_part ? counts[b].caustic : counts[b].global);
    }
    const NodeEncoder encoder(header->frame);
    std::vector<BlockCounts> second(blocks.size());
    in_arena([&] {
      ForEachBlockReadAhead(txn, blocks, true, [&](const tbb::blocked_range<size_t>& r) {
        ImpactBlockScratch scratch;
        for (size_t b = r.begin(); b != r.end(); ++b) {
          PhotonNode* out = map.nodes + offset[b];
          const uint64_t room_left = offset[b + 1] - offset[b];
          uint64_t filled = 0;
          second[b].status = ForEachImpact(blocks[b], &scratch, [&](const PhotonImpact& p) {
            const bool is_caustic = caustic_map && (p.kd_axis & kImpactCausticFlag);
            if (is_caustic != caustic_part) return;
            if (filled < room_left) {
              PhotonNode node = encoder.Encode(p);
              node.set_kd_axis(0);
              out[filled] = node;
            }
            ++filled;
          });
          if (second[b].status.ok() && filled != room_left) {
            second[b].status =
                Status::Corruption(blocks[b].where + ": impact block changed between two reads");
          }
        }
      });
    });
    CELLAR_RETURN_IF_ERROR(FirstError(second));
    in_arena([&] {
      BuildLeftBalancedKdTreeInPlace(map.nodes, size_t(n), header->frame, KdTreeBuild::kParallel);
    });
    return FinishPhotonMap(txn, t, &map, *header);
  };
  CELLAR_RETURN_IF_ERROR(build_map(false, global, global_bounds, &job->header));
  if (caustic > 0) {
    CELLAR_RETURN_IF_ERROR(build_map(true, caustic, caustic_bounds, &job->caustic_header));
  } else {
    job->caustic_header = PhotonMapHeader();
    CELLAR_RETURN_IF_ERROR(DeleteCausticMap(txn, t, room));
  }
  job->photons = size_t(global);
  job->caustic = size_t(caustic);
  if (consume) {
    uint64_t deleted;
    CELLAR_RETURN_IF_ERROR(DeleteRoomImpacts(txn, t, room, &deleted));
    if (deleted != job->block_impacts) {
      return Status::Corruption("room " + std::to_string(room) + ": " + std::to_string(deleted) +
                                " impacts to delete, " + std::to_string(job->block_impacts) +
                                " read for its maps");
    }
  }
  return Status::OK();
}

// What the pipeline's stages share. Reading the next room and writing an earlier one overlap: a
// commit waiting for the disk holds up neither the reads nor the builds (Update, when it must
// grow the map, waits for the read transaction to end).
class MapBuildRun {
 public:
  MapBuildRun(BuildingDb& db, const MapBuildOptions& options, uint32_t room_count, bool consume)
      : db_(db),
        options_(options),
        room_count_(room_count),
        consume_(consume),
        start_(std::chrono::steady_clock::now()) {}

  // Stage 1 (serial): the next room to build, with its impacts; nullptr when there is none left
  // or the run failed.
  RoomJob* ReadNext() {
    if (stop_.load()) return nullptr;
    ReadTransaction txn;
    Status s = db_.env().BeginRead(&txn);
    if (!s.ok()) return Fail(next_room_, s);
    const BuildingTables& t = db_.tables();
    for (; next_room_ < room_count_; ++next_room_) {
      const uint32_t room = next_room_;
      // A room's maps are kept only when they hold exactly its impacts; others (built by an
      // older build from an interrupted trace since resumed) are built again and replaced.
      bool replace = false, consumed = false, has_map = false;
      uint64_t in_maps = 0, impacts = 0;
      std::vector<ImpactBlockRef> blocks;
      s = MapState(txn, t, room, options_.rebuild, db_.path(), &in_maps, &has_map, &consumed);
      if (s.ok()) s = ListImpactBlocks(txn, t, room, &blocks);
      if (s.ok()) s = CountImpactsInBlocks(txn, blocks, &impacts);
      if (!s.ok()) return Fail(room, s);
      if (consumed && impacts > 0) {
        // Only a trace could have stored them, and it refuses rooms whose maps consumed theirs.
        return Fail(room, Status::Corruption("room " + std::to_string(room) + " has " +
                                             std::to_string(impacts) +
                                             " impacts beside maps that consumed its impacts"));
      }
      // Maps that hold exactly the room's impacts are kept, unless they are a preview's copy and
      // this run consumes the impacts. Others (built by an older build from an interrupted trace
      // since resumed) are built again and replaced.
      if (!options_.rebuild) {
        if (MapsMatchImpacts(has_map, consumed, in_maps, impacts) && (consumed || !consume_)) {
          rooms_skipped_++;
          continue;
        }
        if (has_map) {
          replace = true;
          rooms_replaced_++;
        }
      }
      RoomJob* job = TakeJob();
      job->room = room;
      job->replace = replace;
      job->from_maps = consumed;
      job->in_place = !consumed && impacts >= std::max(options_.in_place_photons, kMinInPlace);
      job->counted = false;
      if (job->in_place) {  // the writer reads its blocks, in its transaction
        job->photons = size_t(impacts);
        job->caustic = 0;
        job->block_impacts = impacts;
        ++next_room_;
        return job;
      }
      size_t count;
      // A room whose maps consumed its impacts is rebuilt from its maps' photons.
      s = consumed ? GatherMapPhotons(txn, t, room, &job->impacts, &count)
                   : GatherImpacts(txn, room, blocks, impacts, &job->impacts, &count);
      job->block_impacts = consumed ? 0 : count;
      if (!s.ok()) {
        ReturnJob(job);
        return Fail(room, s);
      }
      if (options_.caustic_map) {
        SplitCaustics(job, count);
      } else {
        job->photons = count;
        job->caustic = 0;
      }
      ++next_room_;
      return job;
    }
    return nullptr;
  }

  // Stage 2 (parallel).
  // A room without impacts gets no map at all; the caustic tree is built only when the room has
  // caustic photons.
  void Build(RoomJob* job) {
    if (job->in_place) return;  // built by the writer
    job->header = PhotonMapHeader();
    job->caustic_header = PhotonMapHeader();
    if (job->empty()) return;
    PhotonNode* tree = static_cast<PhotonNode*>(
        job->trees.Reserve((job->photons + job->caustic) * sizeof(PhotonNode)));
    PhotonImpact* impacts = job->impact_data();
    // Each build encodes its photons' nodes over them (the global part's nodes end before the
    // caustic part begins), so the room's impacts are garbage afterwards.
    if (job->photons > 0) {
      BuildLeftBalancedKdTreeOverInput(impacts, job->photons, tree, &job->header,
                                       KdTreeBuild::kParallel, &job->scratch);
    }
    if (job->caustic > 0) {
      BuildLeftBalancedKdTreeOverInput(impacts + job->photons, job->caustic, tree + job->photons,
                                       &job->caustic_header, KdTreeBuild::kParallel, &job->scratch);
    }
  }

  // Stage 3 (serial, in room order): hands the room to the writer thread, waiting while the
  // writer holds kWaitingRooms rooms and the room would take it past kWaitingBytes.
  void Write(RoomJob* job) {
    if (stop_.load()) {  // a later room than the failed write: leave it for the next run
      ReturnJob(job);
      return;
    }
    if (job->empty()) {
      summary_.rooms_without_impacts++;
      if (!options_.rebuild && !job->replace) {  // nothing to write: the room was read, empty
        ReturnJob(job);
        return;
      }
    }
    const uint64_t bytes = JobBytes(*job);
    CheckNoTransactionHeld("room in the map writer's queue");
    MutexLock lock(&queue_mutex_);
    while (!(rooms_with_writer_ < kWaitingRooms || with_writer_ + bytes <= kWaitingBytes)) {
      queue_space_.Wait(&queue_mutex_);
    }
    job->queued_bytes = bytes;
    queue_.push_back(job);
    with_writer_ += bytes;
    ++rooms_with_writer_;
    queue_ready_.SignalAll();
  }

  // The writer thread: writes the queued rooms in room order, until the pipeline has ended and the
  // queue is empty. A room built in allocated memory goes into the open stream transaction and its
  // job back to the pool at once; a room built in place gets a transaction of its own (so that one
  // transaction holds at most one such room's pages), after the stream's commit.
  void StartWriter() {
    writer_ = std::thread([this] {
      std::vector<RoomJob*> batch;
      for (;;) {
        {
          MutexLock lock(&queue_mutex_);
          while (queue_.empty() && !closed_) queue_ready_.Wait(&queue_mutex_);
          if (queue_.empty()) break;  // closed and drained
          batch.assign(queue_.begin(), queue_.end());
          queue_.clear();
        }
        for (RoomJob* job : batch) {
          if (job->in_place) {
            CommitStream();
            CommitInPlace(job);
          } else {
            StreamRoom(*job);
          }
          const uint64_t bytes = job->queued_bytes;
          ReturnJob(job);
          MutexLock lock(&queue_mutex_);
          with_writer_ -= bytes;
          --rooms_with_writer_;
          queue_space_.SignalAll();
        }
      }
      CommitStream();
    });
  }

  // After the pipeline: lets the writer finish the queue and waits for it.
  void StopWriter() {
    {
      MutexLock lock(&queue_mutex_);
      closed_ = true;
      queue_ready_.SignalAll();
    }
    CheckNoTransactionHeld("the map writer's last commit");
    if (writer_.joinable()) writer_.join();
  }

 private:
  // What the progress line and the summary count of a room once its maps are committed.
  struct WrittenRoom {
    uint32_t room = 0;
    uint64_t photons = 0, caustic = 0;  // in the global and in the caustic map
  };
  static WrittenRoom Written(const RoomJob& j) {
    return {j.room, j.header.count, j.caustic > 0 ? j.caustic_header.count : 0};
  }

  // The maps' bytes of a room (what a transaction adds for it when no freed page is reused).
  static uint64_t MapBytes(const RoomJob& j) {
    return PhotonMapRecordBytes(j.photons) + PhotonMapRecordBytes(j.caustic);
  }

  // A room built in place, in a transaction of its own (Update: a map growth runs it again, the
  // first pass's counts kept). With write_map its map is written through the file's pages: their
  // blocks are reserved before the transaction (the chunks of 65,536 nodes and their 4 KiB heads).
  void CommitInPlace(RoomJob* job) {
    if (stop_.load()) return;
    db_.env().ReserveForNextWrite(PhotonMapRecordBytes(job->block_impacts) * 257 / 256);
    Status s = db_.env().Update([&](WriteTransaction& txn) -> Status {
      return BuildInPlace(txn, db_.tables(), job, options_.caustic_map, consume_, writer_arena_);
    });
    if (!s.ok()) {
      if (s.IsNoSpace()) {
        s = s.WithContext("the maps of room " + std::to_string(job->room) + " need " +
                          std::to_string((MapBytes(*job) >> 20) + 1) + " MiB");
      }
      stop_.store(true);
      Fail(job->room, s);
      return;
    }
    written_.commits++;
    Count(Written(*job));
  }

  // Writes a room built in allocated memory into the stream transaction, begun when none is open
  // and committed first when the room would take it past its budget.
  void StreamRoom(const RoomJob& j) {
    if (stop_.load()) return;
    const uint64_t bytes = MapBytes(j);
    if (stream_.active() && stream_bytes_ + bytes > stream_room_) CommitStream();
    if (stop_.load()) return;
    if (!stream_.active()) {
      // Room for the budget, or for a room larger than it alone. A room that does not fit in an
      // empty transaction is written all the same: its write fails, naming what it needs.
      Status s =
          db_.env().BeginWriteWithRoom(std::max(kStreamBytes, bytes), &stream_, &stream_room_);
      if (!s.ok()) {
        stop_.store(true);
        Fail(j.room, s);
        return;
      }
      stream_bytes_ = 0;
      stream_rooms_.clear();
    }
    Status s = WriteAllocatedRoom(stream_, j);
    stream_bytes_ += bytes;
    stream_rooms_.push_back(Written(j));
    if (!s.ok()) FailStream(s);
  }

  // Commits the stream transaction (when one is open) and counts its rooms.
  void CommitStream() {
    if (!stream_.active()) return;
    if (stop_.load()) {
      stream_.Abort();
      return;
    }
    Status s = db_.env().CommitWrite(&stream_);
    if (!s.ok()) {
      FailStream(s);
      return;
    }
    written_.commits++;
    for (const WrittenRoom& w : stream_rooms_) Count(w);
  }

  // Ends the run on a failed write or commit of the stream transaction: nothing of it is kept.
  void FailStream(Status s) {
    if (stream_.active()) stream_.Abort();
    if (s.IsNoSpace()) {
      // What the transaction needed: the maps of its rooms (the blocks they consume are freed by
      // it, and reused by later commits).
      s = s.WithContext("the maps of rooms " + std::to_string(stream_rooms_.front().room) + " to " +
                        std::to_string(stream_rooms_.back().room) + " need " +
                        std::to_string((stream_bytes_ >> 20) + 1) + " MiB");
    }
    stop_.store(true);
    Fail(stream_rooms_.front().room, s);
  }

  // A room built in allocated memory, into txn: its maps (a rebuild or a replacement drops the
  // maps a room no longer has photons for) and, consuming, the deletion of its blocks.
  Status WriteAllocatedRoom(WriteTransaction& txn, const RoomJob& j) {
    const BuildingTables& t = db_.tables();
    if (j.empty()) return DeletePhotonMaps(txn, t, j.room);
    const PhotonNode* tree = j.tree_data();
    PhotonMapHeader header = j.header, caustic_header = j.caustic_header;
    if (consume_) {
      header.flags |= kMapConsumedImpacts;
      caustic_header.flags |= kMapConsumedImpacts;
    }
    CELLAR_RETURN_IF_ERROR(WritePhotonMap(txn, t, j.room, header, tree));
    if (j.caustic > 0) {
      CELLAR_RETURN_IF_ERROR(WriteCausticMap(txn, t, j.room, caustic_header, tree + j.photons));
    } else {
      CELLAR_RETURN_IF_ERROR(DeleteCausticMap(txn, t, j.room));
    }
    if (!consume_) return Status::OK();
    // The blocks the maps were built from go in the same transaction: a crash leaves either the
    // blocks or the maps, never both and never neither.
    uint64_t deleted;
    CELLAR_RETURN_IF_ERROR(DeleteRoomImpacts(txn, t, j.room, &deleted));
    if (deleted != j.block_impacts) {
      return Status::Corruption("room " + std::to_string(j.room) + ": " + std::to_string(deleted) +
                                " impacts to delete, " + std::to_string(j.block_impacts) +
                                " read for its maps");
    }
    return Status::OK();
  }

  // The summary and the progress line after w's maps were committed (writer thread).
  void Count(const WrittenRoom& w) {
    if (w.photons + w.caustic == 0) return;
    written_.rooms_built++;
    written_.photons += w.photons + w.caustic;
    written_.bytes_written += PhotonMapRecordBytes(w.photons);
    if (w.caustic > 0) {
      written_.caustic_maps++;
      written_.caustic_photons += w.caustic;
      written_.bytes_written += PhotonMapRecordBytes(w.caustic);
    }
    if (progress_.Due(false)) {
      // The ETA from the photons left at the rate of those built so far: a room's build costs
      // in proportion to its photons, whatever the number of rooms.
      const double secs = Seconds();
      const uint64_t done = written_.photons;
      const double percent =
          total_photons_ > 0 ? 100.0 * double(done) / double(total_photons_) : 100.0;
      const double eta = done > 0 && total_photons_ > done
                             ? secs * double(total_photons_ - done) / double(done)
                             : 0.0;
      char line[160];
      std::snprintf(line, sizeof(line), "room %u of %u, %.1f%% of %llu photons, %.1f s, %s",
                    w.room + 1, room_count_, percent,
                    static_cast<unsigned long long>(total_photons_), secs,
                    FormatTimeLeft(eta).c_str());
      progress_.Show(line, false);
    }
  }

 public:
  // REQUIRES: StopWriter() has returned.
  Status Finish(MapBuildSummary* summary) {
    summary_.rooms_built = written_.rooms_built;
    summary_.photons = written_.photons;
    summary_.bytes_written = written_.bytes_written;
    summary_.caustic_maps = written_.caustic_maps;
    summary_.caustic_photons = written_.caustic_photons;
    summary_.commits = written_.commits;
    summary_.seconds = Seconds();
    summary_.rooms_skipped = rooms_skipped_;
    summary_.rooms_replaced = rooms_replaced_;
    if (progress_.Due(true)) {
      char line[128];
      std::snprintf(line, sizeof(line), "%llu rooms built, %llu skipped, %llu photons, %.2f s",
                    static_cast<unsigned long long>(summary_.rooms_built),
                    static_cast<unsigned long long>(summary_.rooms_skipped),
                    static_cast<unsigned long long>(summary_.photons), summary_.seconds);
      progress_.Show(line, true);
    }
    if (summary != nullptr) *summary = summary_;
    MutexLock lock(&error_mutex_);
    return error_;
  }

 private:
  // A room built in place holds no memory of its own while it waits.
  static uint64_t JobBytes(const RoomJob& job) {
    return job.in_place ? 0 : (job.photons + job.caustic) * kJobBytesPerPhoton;
  }

  // Jobs are recycled rather than freed: only the first rooms pay for fresh pages.
  RoomJob* TakeJob() {
    MutexLock lock(&pool_mutex_);
    if (free_jobs_.empty()) {
      jobs_.push_back(std::make_unique<RoomJob>());
      return jobs_.back().get();
    }
    RoomJob* job = free_jobs_.back();
    free_jobs_.pop_back();
    return job;
  }
  void ReturnJob(RoomJob* job) {
    MutexLock lock(&pool_mutex_);
    free_jobs_.push_back(job);
  }

  // Records the error of the lowest room; returns nullptr for ReadNext's convenience.
  RoomJob* Fail(uint32_t room, const Status& s) {
    MutexLock lock(&error_mutex_);
    if (error_.ok() || room < error_room_) {
      error_ = s;
      error_room_ = room;
    }
    return nullptr;
  }

  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  BuildingDb& db_;
  const MapBuildOptions options_;
  const uint32_t room_count_;
  // Maps of a finished trace consume their room's impact blocks; a preview's are copies.
  const bool consume_;
  const std::chrono::steady_clock::time_point start_;
  // Where the writer builds rooms in place: an arena of its own, so that the threads that help it
  // run only that build while it holds its transaction.
  tbb::task_arena writer_arena_{options_.threads > 0 ? options_.threads
                                                     : tbb::task_arena::automatic};
  ProgressReporter progress_{"maps", options_.progress};  // the writer thread's, after Start
  // The writer thread's stream transaction (StreamRoom), the bytes of maps written into it and
  // its rooms, in room order.
  WriteTransaction stream_;
  uint64_t stream_bytes_ = 0;
  uint64_t stream_room_ = 0;  // what it may add (Environment::BeginWriteWithRoom)
  std::vector<WrittenRoom> stream_rooms_;
  uint32_t next_room_ = 0;       // stage 1 only
  uint64_t rooms_skipped_ = 0;   // stage 1 only
  uint64_t rooms_replaced_ = 0;  // stage 1 only

 public:
  // Photons of every room's impacts, for the progress line's share and ETA (set before the run).
  void SetTotalPhotons(uint64_t photons) { total_photons_ = photons; }

 private:
  uint64_t total_photons_ = 0;
  MapBuildSummary summary_;  // stage 3 only, until Finish
  MapBuildSummary written_;  // the writer thread's counts, until Finish
  Mutex queue_mutex_;
  CondVar queue_ready_;  // a room queued, or closed_
  CondVar queue_space_;  // with_writer_ went down
  // JobBytes of the rooms queued or being committed, and their number.
  uint64_t with_writer_ CELLAR_GUARDED_BY(queue_mutex_) = 0;
  size_t rooms_with_writer_ CELLAR_GUARDED_BY(queue_mutex_) = 0;
  // Rooms built, in room order, not yet taken by the writer.
  std::deque<RoomJob*> queue_ CELLAR_GUARDED_BY(queue_mutex_);
  bool closed_ CELLAR_GUARDED_BY(queue_mutex_) = false;  // the pipeline has ended
  std::thread writer_;
  std::atomic<bool> stop_{false};  // a write failed
  Mutex error_mutex_;
  Status error_ CELLAR_GUARDED_BY(error_mutex_);
  uint32_t error_room_ CELLAR_GUARDED_BY(error_mutex_) = 0;
  Mutex pool_mutex_;
  std::vector<std::unique_ptr<RoomJob>> jobs_ CELLAR_GUARDED_BY(pool_mutex_);  // owns every job
  std::vector<RoomJob*> free_jobs_ CELLAR_GUARDED_BY(pool_mutex_);
};

}  // namespace

Status BuildPhotonMaps(BuildingDb& db, const MapBuildOptions& options, MapBuildSummary* summary) {
  if (summary != nullptr) *summary = MapBuildSummary();
  BuildingMeta meta;
  bool preview = false;
  {
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
    Status s = ReadBuildingMeta(txn, db.tables(), &meta);
    if (s.IsNotFound()) return Status::NotFound(db.path() + ": no building meta");
    CELLAR_RETURN_IF_ERROR(s);
    // Maps come from a finished trace; a preview's from an unfinished one, which deletes a
    // room's maps when it stores more photons there.
    TraceState trace;
    CELLAR_RETURN_IF_ERROR(ReadTraceState(txn, db.tables(), meta.room_count, &trace));
    s = RequireFinishedTrace(trace, db.path(), "cellar maps");
    if (!s.ok() && (!trace.configured || !options.preview)) {
      if (!trace.configured) return s;  // a preview needs a trace too
      return Status::NotReady(s.message() + ", or build preview maps with `cellar maps " +
                              db.path() + " --preview`");
    }
    preview = !trace.finished();
  }
  MapBuildRun run(db, options, meta.room_count, !preview);
  if (options.progress) {
    // The impact blocks' and maps' headers only: a few reads per room.
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
    uint64_t total = 0;
    for (uint32_t r = 0; r < meta.room_count; ++r) {
      uint64_t n, in_maps;
      bool has_map, consumed;
      CELLAR_RETURN_IF_ERROR(CountRoomImpacts(txn, db.tables(), r, &n));
      CELLAR_RETURN_IF_ERROR(
          MapState(txn, db.tables(), r, options.rebuild, db.path(), &in_maps, &has_map, &consumed));
      // A room whose maps are kept is not built (ReadNext makes the same check).
      if (!options.rebuild && MapsMatchImpacts(has_map, consumed, in_maps, n) &&
          (consumed || preview)) {
        continue;
      }
      total += consumed ? in_maps : n;
    }
    run.SetTotalPhotons(total);
  }
  run.StartWriter();
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    // Read (serial) -> build (parallel) -> write (serial, in room order). At most
    // kRoomsInFlight jobs exist; a job travels through the stages as a raw pointer owned by
    // the run's pool.
    auto read = [&](tbb::flow_control& fc) -> RoomJob* {
      RoomJob* job = run.ReadNext();
      if (job == nullptr) fc.stop();
      return job;
    };
    auto build = [&](RoomJob* job) -> RoomJob* {
      run.Build(job);
      return job;
    };
    auto write = [&](RoomJob* job) { run.Write(job); };
    tbb::parallel_pipeline(
        kRoomsInFlight,
        tbb::make_filter<void, RoomJob*>(tbb::filter_mode::serial_in_order, read) &
            tbb::make_filter<RoomJob*, RoomJob*>(tbb::filter_mode::parallel, build) &
            tbb::make_filter<RoomJob*, void>(tbb::filter_mode::serial_in_order, write));
  });
  run.StopWriter();
  Status s = run.Finish(summary);
  if (summary != nullptr) summary->preview = preview;
  return s;
}

Status LargestMapToBuild(BuildingDb& db, const MapBuildOptions& options, uint64_t* photons) {
  *photons = 0;
  BuildingMeta meta;
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  Status s = ReadBuildingMeta(txn, db.tables(), &meta);
  if (s.IsNotFound()) return Status::OK();  // BuildPhotonMaps says what is wrong
  CELLAR_RETURN_IF_ERROR(s);
  for (uint32_t room = 0; room < meta.room_count; ++room) {
    uint64_t n;
    CELLAR_RETURN_IF_ERROR(CountRoomImpacts(txn, db.tables(), room, &n));
    if (n >= std::max(options.in_place_photons, kMinInPlace)) *photons = std::max(*photons, n);
  }
  return Status::OK();
}

}  // namespace cellar
