#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "accel/portal_entry.h"
#include "accel/room_accel.h"
#include "accel/room_cache.h"
#include "base/math.h"
#include "base/mix.h"
#include "base/progress.h"
#include "render/batch_tracer.h"
#include "render/camera.h"
#include "render/light_sampler.h"
#include "render/photon_map.h"
#include "render/portal_gather.h"
#include "render/room_lights.h"

namespace cellar {
// The render's visits, beside the batch they trace (render/batch_tracer.h).
namespace render_detail {
namespace {

Status CheckOptions(const RenderOptions& o) {
  if (o.width <= 0 || o.height <= 0) {
    return Status::InvalidArgument("image size " + std::to_string(o.width) + "x" +
                                   std::to_string(o.height) + " is empty");
  }
  if (uint64_t(o.width) * uint64_t(o.height) > UINT32_MAX) {
    return Status::InvalidArgument("image of " + std::to_string(o.width) + "x" +
                                   std::to_string(o.height) +
                                   " pixels does not fit 32-bit pixel numbers");
  }
  if (o.spp <= 0) return Status::InvalidArgument("spp must be positive");
  if (o.k_nearest == 0) return Status::InvalidArgument("k_nearest must be positive");
  if (!(o.max_radius > 0)) return Status::InvalidArgument("max_radius must be positive");
  if (o.caustic_k_nearest == 0) {
    return Status::InvalidArgument("caustic_k_nearest must be positive");
  }
  if (!(o.caustic_max_radius > 0)) {
    return Status::InvalidArgument("caustic_max_radius must be positive");
  }
  if (o.final_gather_rays > kMaxFinalGatherRays) {
    return Status::InvalidArgument("--final-gather takes 0 to " +
                                   std::to_string(kMaxFinalGatherRays) + " rays, not " +
                                   std::to_string(o.final_gather_rays));
  }
  if (o.max_depth > UINT16_MAX) {
    return Status::InvalidArgument("max_depth " + std::to_string(o.max_depth) + " exceeds " +
                                   std::to_string(UINT16_MAX));
  }
  const float fov = o.camera.vertical_fov_degrees;
  if (!(fov > 0 && fov < 180)) {
    return Status::InvalidArgument("vertical field of view " + std::to_string(fov) +
                                   " degrees is not in (0, 180)");
  }
  return Status::OK();
}

// The whole render: the scheduler and the room visits.
class RenderRun {
 public:
  RenderRun(BuildingDb& db, const RenderOptions& o, RenderSummary* summary)
      : db_(db),
        t_(db.tables()),
        opt_(o),
        summary_(summary),
        sums_(size_t(o.width) * size_t(o.height)),
        total_samples_(uint64_t(o.width) * uint64_t(o.height) * uint64_t(o.spp)),
        arena_(o.threads > 0 ? o.threads : tbb::task_arena::automatic) {}

  Status Run(Image* image) {
    {
      ReadTransaction txn;
      CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&txn));
      // Light visibility and photon maps come from the trace: a finished one, or a preview.
      if (!opt_.preview) {
        TraceState trace;
        CELLAR_RETURN_IF_ERROR(ReadTraceState(txn, t_, db_.meta().room_count, &trace));
        CELLAR_RETURN_IF_ERROR(RequireFinishedTrace(trace, db_.path(), "cellar render"));
      }
      Room room;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t_, opt_.camera.room, &room));
      CELLAR_RETURN_IF_ERROR(MakeCameraFrame(opt_, room, &camera_));
    }
    // Rays left by a render killed half-way belong to no image.
    CELLAR_RETURN_IF_ERROR(
        db_.env().Update([&](WriteTransaction& txn) { return txn.Clear(t_.rays); }));
    CELLAR_RETURN_IF_ERROR(RayDevice::Create(&device_));

    uint32_t room;
    while (PickRoom(&room)) CELLAR_RETURN_IF_ERROR(Visit(room));
    ReportProgress(true);

    image->width = opt_.width;
    image->height = opt_.height;
    image->rgb.resize(3 * size_t(opt_.width) * size_t(opt_.height));
    const double inv_spp = 1.0 / double(opt_.spp);
    for (size_t i = 0; i < image->rgb.size(); ++i) image->rgb[i] = float(sums_.Get(i) * inv_spp);
    summary_->rooms_touched = touched_.size();
    summary_->rooms_seen = seen_.size();
    summary_->lights_sampled =
        uint64_t(std::count(light_sampled_.begin(), light_sampled_.end(), 1));
    return Status::OK();
  }

 private:
  uint64_t Work(uint32_t room) const {
    auto it = queued_.find(room);
    uint64_t w = it == queued_.end() ? 0 : it->second;
    if (room == opt_.camera.room) w += total_samples_ - generated_;
    return w;
  }

  // The paper's scheduler: the room with the most rays waiting (ties: the lowest id).
  bool PickRoom(uint32_t* room) const {
    uint64_t best = Work(opt_.camera.room);
    *room = opt_.camera.room;
    for (const auto& entry : queued_) {
      const uint32_t r = entry.first;
      const uint64_t w = Work(r);
      if (w > best || (w == best && w > 0 && r < *room)) {
        best = w;
        *room = r;
      }
    }
    return best > 0;
  }

  Status LoadRoom(const ReadTransaction& txn, uint32_t id, LoadedRoom* lr) {
    if (opt_.indirect) CELLAR_RETURN_IF_ERROR(CheckRoomMaps(txn, t_, id, db_.path(), opt_.preview));
    lr->geometry = cache_.Get(id);
    if (!lr->geometry) {
      auto fresh = std::make_shared<LoadedRoomGeometry>();
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t_, id, &fresh->room, &validated_));
      CELLAR_RETURN_IF_ERROR(
          LoadRoomAccel(opt_.accel, *device_, txn, t_, fresh->room, &fresh->accel));
      lr->geometry = std::move(fresh);
      cache_.Put(id, lr->geometry);
      ++summary_->room_loads;
    }
    const Room& room = lr->geometry->room;
    lr->neighbours.clear();
    if (opt_.indirect && opt_.through_portals) {
      CELLAR_RETURN_IF_ERROR(
          ReadPortalNeighbours(txn, t_, room, &origins_, &validated_, &lr->neighbours));
    }
    std::vector<RoomLight> lights;
    CELLAR_RETURN_IF_ERROR(ReadRoomLights(txn, t_, id, room, &lights));
    std::vector<ShadingLight> placed;
    for (const RoomLight& l : lights) {
      // The room's own lights: origin - room.origin is exactly 0.
      placed.push_back(PlaceLight(l.light, (l.origin - room.origin).ToFloat()));
    }
    Vec3f lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (Vec3f v : room.vertices) lo = Min(lo, v), hi = Max(hi, v);
    uint32_t max_id = 0;
    for (const ShadingLight& l : placed) max_id = std::max(max_id, l.id);
    if (!placed.empty() && light_sampled_.size() <= max_id) light_sampled_.resize(max_id + 1, 0);
    lr->light_sampled = light_sampled_.data();  // no batch runs while it grows
    lr->lights.Reset(std::move(placed), lo, hi, opt_.shadow_rays_per_hit);
    return Status::OK();
  }

  void ReserveScratch(ThreadScratch* sc) const {
    sc->gather.Reserve(std::max(opt_.k_nearest, opt_.caustic_k_nearest));
    const size_t caustic = std::max(CausticCap(opt_), opt_.caustic_k_nearest + 1);
    if (sc->caustic_found.size() < caustic) sc->caustic_found.resize(caustic);
  }

  // One room load: batches until the room has no ray waiting.
  Status Visit(uint32_t id) {
    ++summary_->room_visits;
    touched_.insert(id);
    LoadedRoom lr;
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&txn));
    CELLAR_RETURN_IF_ERROR(LoadRoom(txn, id, &lr));
    const size_t budget =
        std::max(kRayBlockRays, size_t(opt_.rays_per_batch) / (lr.lights.max_rays_per_hit() + 1 +
                                                               size_t(opt_.final_gather_rays)));
    for (bool first_batch = true;; first_batch = false) {
      if (!txn.active()) CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&txn));
      PhotonMapMemory map_fallback, caustic_fallback;
      PhotonMapView map, caustic_map;
      Status s = ReadPhotonMap(txn, t_, id, &map_fallback, &map);
      if (s.IsNotFound()) {
        lr.photons = PhotonMap();
      } else {
        CELLAR_RETURN_IF_ERROR(s);
        lr.photons = PhotonMap(map);
      }
      s = ReadCausticMap(txn, t_, id, &caustic_fallback, &caustic_map);
      if (s.IsNotFound()) {
        lr.caustics = PhotonMap();
      } else {
        CELLAR_RETURN_IF_ERROR(s);
        lr.caustics = PhotonMap(caustic_map);
      }
      std::deque<PhotonMapMemory> neighbour_fallbacks;
      CELLAR_RETURN_IF_ERROR(ViewNeighbourMaps(txn, t_, &lr.neighbours, &neighbour_fallbacks));
      lr.any_caustics = lr.caustics.size() > 0;  // the room's own (portal_gather.h)
      lr.any_photons = lr.photons.size() > 0;
      for (const PortalNeighbour& n : lr.neighbours) lr.any_photons |= n.map.size() > 0;
      if (first_batch && opt_.indirect && lr.any_caustics) {
        lr.caustic_bandwidth.assign(lr.caustics.size(), 0.0f);
        arena_.execute([&] {
          tbb::parallel_for(tbb::blocked_range<size_t>(0, lr.caustics.size(), 1024),
                            [&](const tbb::blocked_range<size_t>& range) {
                              ThreadScratch& sc = scratch_.local();
                              ReserveScratch(&sc);
                              for (size_t i = range.begin(); i < range.end(); ++i) {
                                lr.caustic_bandwidth[i] = CausticBandwidth(
                                    lr.caustics, i, opt_.caustic_k_nearest, opt_.caustic_max_radius,
                                    sc.caustic_found.data());
                              }
                            });
        });
      }
      if (first_batch && opt_.indirect && opt_.final_gather_rays > 0 &&
          opt_.precomputed_irradiance) {
        lr.photon_irradiance.reset(new Vec3f[lr.photons.size()]);
        lr.irradiance_state.reset(new std::atomic<uint8_t>[lr.photons.size()]());
      }
      if (first_batch) {  // the maps do not change during a render
        auto reflected = [](const PhotonMap& m) {
          for (size_t i = 0; i < m.size(); ++i) {
            if (m.nodes()[i].bounce() >= 1) return true;
          }
          return false;
        };
        lr.indirect_photons = reflected(lr.photons);
        for (const PortalNeighbour& n : lr.neighbours) {
          lr.indirect_photons = lr.indirect_photons || reflected(n.map);
        }
      }

      // The first blocks of the room, up to the budget (at least one).
      std::vector<uint64_t> seqs;
      std::vector<MappedArray<QueuedRay>> blocks;
      std::vector<size_t> block_start;
      MisalignedBlocks<QueuedRay> fallbacks;
      size_t from_blocks = 0;
      CELLAR_RETURN_IF_ERROR(
          ForEachRayBlock(txn, t_, id, &fallbacks,
                          [&](uint64_t seq, MappedArray<QueuedRay> items, bool* stop) -> Status {
                            seqs.push_back(seq);
                            block_start.push_back(from_blocks);
                            blocks.push_back(items);
                            from_blocks += items.size();
                            *stop = from_blocks >= budget;
                            return Status::OK();
                          }));
      uint64_t from_camera = 0;
      if (id == opt_.camera.room && from_blocks < budget) {
        from_camera = std::min<uint64_t>(total_samples_ - generated_, budget - from_blocks);
      }
      if (seqs.empty() && from_camera == 0) break;

      // Trace. Items [0, from_blocks) are the stored rays, the rest camera samples.
      BatchTracer tracer(lr, opt_, camera_, &sums_);
      const uint64_t first_sample = generated_;
      const size_t items = from_blocks + size_t(from_camera);
      auto trace_range = [&](const tbb::blocked_range<size_t>& range) {
        ThreadScratch& sc = scratch_.local();
        ReserveScratch(&sc);
        // The block holding item i is the last one starting at or before i.
        size_t b = size_t(std::upper_bound(block_start.begin(), block_start.end(), range.begin()) -
                          block_start.begin());
        for (size_t i = range.begin(); i < range.end(); ++i) {
          if (i >= from_blocks) {
            tracer.TraceCameraSample(first_sample + (i - from_blocks), &sc);
            continue;
          }
          while (b < blocks.size() && block_start[b] <= i) ++b;
          tracer.TraceQueued(blocks[b - 1][i - block_start[b - 1]], &sc);
        }
      };
      arena_.execute(
          [&] { tbb::parallel_for(tbb::blocked_range<size_t>(0, items, 256), trace_range); });
      lr.photons = PhotonMap();
      lr.caustics = PhotonMap();
      ForgetNeighbourMaps(&lr.neighbours);
      txn.Close();  // every view above is invalid from here on
      blocks.clear();
      fallbacks.clear();

      CELLAR_RETURN_IF_ERROR(WriteBatch(id, seqs));
      auto it = queued_.find(id);
      if (it != queued_.end()) {
        it->second -= std::min<uint64_t>(it->second, from_blocks);
        if (it->second == 0) queued_.erase(it);
      }
      generated_ += from_camera;
      ++summary_->batches;
      traced_items_ += items;
      ReportProgress(false);
      if (Work(id) == 0) break;
    }
    return Status::OK();
  }

  // The share of the work done and the time left. Every camera sample has cost, so far,
  // traced_items_ / generated_ rays (its own and the rays it queued in other rooms), so the work
  // left is the samples not yet generated at that cost plus the rays waiting, at the rate of the
  // rays traced so far.
  void ReportProgress(bool final_line) {
    if (!progress_.Due(final_line)) return;
    uint64_t waiting = 0;
    for (const auto& [r, n] : queued_) waiting += n;
    const double secs = std::chrono::duration<double>(Clock::now() - start_).count();
    const double per_sample = generated_ > 0 ? double(traced_items_) / double(generated_) : 1.0;
    const double left = double(total_samples_ - generated_) * per_sample + double(waiting);
    const double done = double(traced_items_);
    const double percent = done + left > 0 ? 100.0 * done / (done + left) : 100.0;
    const double eta = done > 0 && secs > 0 ? left / (done / secs) : -1.0;
    char line[200];
    std::snprintf(line, sizeof(line),
                  "%.1f%%, %llu room visits, camera samples %llu of %llu, %llu rays waiting in "
                  "%zu rooms, %s",
                  final_line ? 100.0 : percent, (unsigned long long)summary_->room_visits,
                  (unsigned long long)generated_, (unsigned long long)total_samples_,
                  (unsigned long long)waiting, queued_.size(),
                  FormatTimeLeft(final_line ? 0 : eta).c_str());
    progress_.Show(line, final_line);
  }

  // Deletes the consumed blocks of `room` and appends every thread's queued rays to the rooms
  // they are bound for, in one write transaction.
  Status WriteBatch(uint32_t room, const std::vector<uint64_t>& consumed) {
    std::set<uint32_t> neighbours;
    for (ThreadScratch& sc : scratch_) {
      for (const NeighbourQueue& q : sc.queues) {
        if (!q.rays.empty()) neighbours.insert(q.room);
      }
    }
    // Runs again from the start after a map growth: it only reads `consumed` and the queues.
    CELLAR_RETURN_IF_ERROR(db_.env().Update([&](WriteTransaction& txn) -> Status {
      for (uint64_t seq : consumed) {
        CELLAR_RETURN_IF_ERROR(DeleteRayBlock(txn, t_, room, seq));
      }
      for (uint32_t n : neighbours) {
        uint64_t seq;
        CELLAR_RETURN_IF_ERROR(NextBlockSequence(txn, t_.rays, n, &seq));
        for (ThreadScratch& sc : scratch_) {
          for (const NeighbourQueue& q : sc.queues) {
            if (q.room != n) continue;
            for (size_t i = 0; i < q.rays.size(); i += kRayBlockRays) {
              const size_t count = std::min(kRayBlockRays, q.rays.size() - i);
              CELLAR_RETURN_IF_ERROR(WriteRayBlock(txn, t_, n, seq++, q.rays.data() + i, count));
            }
          }
        }
      }
      return Status::OK();
    }));
    for (ThreadScratch& sc : scratch_) {
      if (sc.camera_rays > 0) seen_.insert(room);
      for (NeighbourQueue& q : sc.queues) {
        queued_[q.room] += q.rays.size();
        q.rays.clear();  // keeps its capacity for the next batch
      }
      summary_->camera_rays += sc.camera_rays;
      summary_->shadow_rays += sc.shadow_rays;
      summary_->rays_through_portals += sc.queued;
      summary_->indirect_gathers += sc.indirect_gathers;
      summary_->caustic_gathers += sc.caustic_gathers;
      summary_->gather_rays += sc.gather_rays;
      sc.gather_rays = 0;
      summary_->neighbour_queries += sc.gather.neighbour_queries() - sc.reported_neighbour_queries;
      sc.reported_neighbour_queries = sc.gather.neighbour_queries();
      sc.camera_rays = sc.shadow_rays = sc.queued = 0;
      sc.indirect_gathers = sc.caustic_gathers = 0;
    }
    for (auto it = queued_.begin(); it != queued_.end();) {
      it = it->second == 0 ? queued_.erase(it) : std::next(it);
    }
    return Status::OK();
  }

  BuildingDb& db_;
  const BuildingTables& t_;
  const RenderOptions& opt_;
  RenderSummary* summary_;
  PixelSums sums_;
  const uint64_t total_samples_;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start_ = Clock::now();
  ProgressReporter progress_{"render", opt_.progress};
  uint64_t traced_items_ = 0;            // rays traced so far, stored and camera (progress)
  uint64_t generated_ = 0;               // camera samples traced so far
  std::map<uint32_t, uint64_t> queued_;  // rays waiting in the rays table, per room
  std::set<uint32_t> touched_;
  std::set<uint32_t> seen_;             // rooms a camera ray segment was cast in
  std::vector<uint8_t> light_sampled_;  // LoadedRoom::light_sampled
  CameraFrame camera_;
  std::unique_ptr<RayDevice> device_;
  RoomCache cache_{opt_.cache_bytes};
  // Rooms validated once per render: the views' rooms are loaded again and again.
  ValidatedRooms validated_;
  std::map<uint32_t, Vec3d> origins_;  // rooms' origins, for the portal neighbours' frames
  tbb::task_arena arena_;
  tbb::enumerable_thread_specific<ThreadScratch> scratch_;
};

}  // namespace
}  // namespace render_detail

Status CameraFromView(BuildingDb& db, const std::string& view_name, CameraSpec* camera) {
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  View v;
  CELLAR_RETURN_IF_ERROR(ReadView(txn, db.tables(), view_name, &v));
  camera->room = v.room;
  camera->eye = v.eye;
  camera->target = v.target;
  camera->up = v.up;
  camera->vertical_fov_degrees = v.vertical_fov_degrees;
  return Status::OK();
}

Status RenderImage(BuildingDb& db, const RenderOptions& options, Image* image,
                   RenderSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  RenderSummary local;
  if (!summary) summary = &local;
  *summary = RenderSummary();
  CELLAR_RETURN_IF_ERROR(render_detail::CheckOptions(options));
  render_detail::RenderRun run(db, options, summary);
  Status s = run.Run(image);
  summary->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

uint64_t RenderMemoryBytes(const RenderOptions& options, uint64_t largest_room_triangles) {
  const uint64_t pixels =
      uint64_t(std::max(options.width, 0)) * uint64_t(std::max(options.height, 0));
  // PixelSums (3 fixed-point sums a pixel) and the Image (3 floats a pixel) it is copied into.
  uint64_t bytes = pixels * (3 * sizeof(int64_t) + 3 * sizeof(float));
  // The rays a batch queues for the neighbours, in vectors that grow by doubling, and the blocks
  // it reads when they cannot be viewed in place: about rays_per_batch rays each.
  bytes += 3 * uint64_t(options.rays_per_batch) * sizeof(QueuedRay);
  const uint64_t threads =
      uint64_t(options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency());
  // Each thread's PortalGather: two FoundPhoton arrays and the merged list for 8 neighbours.
  bytes += threads * std::max(options.k_nearest, options.caustic_k_nearest) *
           (2 * sizeof(FoundPhoton) + 9 * sizeof(GatheredPhoton));
  // And its caustic scratch. Not counted: a visit's per-photon arrays (a caustic photon's
  // bandwidth, 4 bytes; with final gathering a photon's irradiance, 12 bytes), which scale with
  // the room's map, not with the options.
  bytes += threads *
           uint64_t(std::max(render_detail::CausticCap(options), options.caustic_k_nearest + 1)) *
           sizeof(FoundPhoton);
  // A room decoded with its Embree BVH takes about 85 bytes a triangle (docs/architecture.md,
  // "Acceleration structures and the room cache"); the cache keeps others up to its budget.
  constexpr uint64_t kLoadedRoomBytesPerTriangle = 85;
  bytes += largest_room_triangles * kLoadedRoomBytesPerTriangle + options.cache_bytes;
  return bytes;
}

}  // namespace cellar
