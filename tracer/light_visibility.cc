#include "tracer/light_visibility.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_set>

#include "accel/portal_entry.h"
#include "accel/room_cache.h"
#include "base/math.h"
#include "tracer/plan.h"
#include "tracer/random.h"
#include "tracer/visit_accel.h"

namespace cellar {
namespace {

constexpr uint32_t kNoRoom = std::numeric_limits<uint32_t>::max();
// Separates the light rays' random numbers from the photons' (which key on light and photon).
constexpr uint64_t kLightRaySeedMix = 0x6c69676874726179ull;  // "lightray"
// A ray crossing more portals than this stops (a building handing it back and forth).
constexpr uint32_t kMaxCrossings = 1024;
// Rooms loaded at once, a wave: their records are read in turn through the pass's snapshot (a
// transaction is one thread's), then decoded and given their structures in parallel. Loaded one
// at a time, a room's decoding ran on one core while the other waited.
constexpr size_t kRoomsPerWave = 4;

struct SourceLight {
  VisibleLight light;  // its room, that room's origin, the light
  Vec3d corner;        // world: the point, or the rect's corner
  Vec3d normal;        // rect: unit normal of the side it emits to
};

struct LightRay {
  Vec3d origin;             // world: the light's point, then each portal's crossing point
  Vec3f dir;                // unit
  uint32_t light = 0;       // index into the batch's lights
  uint32_t from = kNoRoom;  // the room it came from through a portal (kNoRoom: at the light)
  uint32_t crossings = 0;
};

class RayPass {
 public:
  RayPass(const Transaction& txn, const BuildingTables& t, const LightRayOptions& o,
          LightRaySummary* summary, ValidatedRooms* validated)
      : txn_(txn), t_(t), o_(o), summary_(summary), validated_(validated), cache_(o.cache_bytes) {}

  Status Run(uint32_t first_room, uint32_t end_room,
             std::map<uint32_t, std::vector<VisibleLight>>* found) {
    CELLAR_RETURN_IF_ERROR(RayDevice::Create(&device_));
    for (uint32_t id = first_room; id < end_room; ++id) {
      Room room;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn_, t_, id, &room, validated_));
      for (const Light& l : room.lights) {
        if (!(MaxComponent(l.power) > 0)) continue;  // a dark light lights nothing
        SourceLight s;
        s.light = VisibleLight{id, room.origin, l};
        s.corner = room.origin + Vec3d(l.position);
        if (l.kind == LightKind::kRect) {
          const Vec3f n = Cross(l.edge_u, l.edge_v);
          const double len = Length(n);
          if (!(len > 0)) continue;  // a degenerate rectangle emits nothing
          s.normal = {n.x / len, n.y / len, n.z / len};
        }
        lights_.push_back(s);
        Aim(uint32_t(lights_.size() - 1), id, room);
      }
    }
    for (;;) {
      PickRooms();
      if (picked_.empty()) break;
      CELLAR_RETURN_IF_ERROR(Visit());
    }
    found->clear();
    for (uint64_t pair : pairs_) {
      const uint32_t room = uint32_t(pair >> 32), light = uint32_t(pair);
      (*found)[room].push_back(lights_[light].light);
    }
    for (auto& [room, list] : *found) {
      std::sort(list.begin(), list.end(), [](const VisibleLight& a, const VisibleLight& b) {
        return a.light.id < b.light.id;
      });
    }
    summary_->pairs_found += pairs_.size();
    return Status::OK();
  }

 private:
  // Rays from light `li` to random points of each portal of `room` (loaded, id `id`), but those
  // leading back into the light's own room.
  void Aim(uint32_t li, uint32_t id, const Room& room) {
    const SourceLight& s = lights_[li];
    const uint32_t n = o_.samples_per_portal;
    const PathKey key(o_.seed ^ kLightRaySeedMix, (uint64_t(s.light.light.id) << 32) | id);
    for (size_t pi = 0; pi < room.portals.size(); ++pi) {
      const Portal& p = room.portals[pi];
      if (p.neighbour == s.light.room || p.triangle_count == 0) continue;
      // The portal's triangles by area, for a uniform point on the portal.
      double total = 0;
      areas_.clear();
      for (uint32_t k = 0; k < p.triangle_count; ++k) {
        const Triangle& tri = room.triangles[p.first_triangle + k];
        const Vec3f a = room.vertices[tri.v[0]], b = room.vertices[tri.v[1]],
                    c = room.vertices[tri.v[2]];
        total += 0.5 * double(Length(Cross(b - a, c - a)));
        areas_.push_back(total);
      }
      if (!(total > 0)) continue;
      for (uint32_t i = 0; i < n; ++i) {
        PathRandom rng(key, uint32_t(pi) * n + i);
        const double pick = double(rng.Uniform()) * total;
        uint32_t k = 0;
        while (k + 1 < p.triangle_count && areas_[k] <= pick) ++k;
        const Triangle& tri = room.triangles[p.first_triangle + k];
        const Vec3d a(room.vertices[tri.v[0]]), b(room.vertices[tri.v[1]]),
            c(room.vertices[tri.v[2]]);
        const double su = std::sqrt(double(rng.Uniform())), v = double(rng.Uniform());
        const double wa = 1 - su, wb = su * (1 - v), wc = su * v;
        const Vec3d target{room.origin.x + a.x * wa + b.x * wb + c.x * wc,
                           room.origin.y + a.y * wa + b.y * wb + c.y * wc,
                           room.origin.z + a.z * wa + b.z * wb + c.z * wc};
        Vec3d from = s.corner;
        if (s.light.light.kind == LightKind::kRect) {
          const double fu = rng.Uniform(), fv = rng.Uniform();
          const Light& l = s.light.light;
          from = {from.x + l.edge_u.x * fu + l.edge_v.x * fv,
                  from.y + l.edge_u.y * fu + l.edge_v.y * fv,
                  from.z + l.edge_u.z * fu + l.edge_v.z * fv};
        }
        Vec3d d{target.x - from.x, target.y - from.y, target.z - from.z};
        const double len = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
        if (!(len > 0)) continue;
        d = {d.x / len, d.y / len, d.z / len};
        if (s.light.light.kind == LightKind::kRect &&
            !(d.x * s.normal.x + d.y * s.normal.y + d.z * s.normal.z > 0)) {
          continue;  // behind a one-sided rectangle: it sends nothing that way
        }
        queues_[s.light.room].push_back(LightRay{from, d.ToFloat(), li, kNoRoom, 0});
      }
    }
  }

  // One room of a wave: what its load needs, read in turn through the snapshot, and what the
  // load gives.
  struct RoomLoad {
    uint32_t id = 0;
    uint64_t waiting = 0;  // rays waiting when the wave was picked: they choose the structure
    MappedBytes room_record, grid_record;  // views through txn_
    std::string room_where, grid_where;
    Status grid_status;  // of reading grid_record: OK, NotFound (no grid) or the error
    std::shared_ptr<const LoadedRoomGeometry> loaded;
    bool from_cache = false, read_grid = false, fell_back = false;
    Status status;
  };

  // The structure a tracer visit of as many impacts as `waiting` rays would take: mostly the
  // stored grid (decoded, never built), since a room's rays are few against its triangles.
  VisitAccel StructureFor(const Room& room, uint64_t waiting) const {
    const uint64_t photons = uint64_t(std::ceil(double(waiting) / kImpactsPerPhoton));
    return ChooseVisitAccel(o_.accel, true, photons, room.triangles.size());
  }

  // The next wave: up to kRoomsPerWave rooms, those with the most rays waiting (the lowest ids
  // among equals), most first.
  void PickRooms() {
    picked_.clear();
    for (const auto& [room, rays] : queues_) picked_.emplace_back(rays.size(), room);
    const size_t n = std::min(picked_.size(), kRoomsPerWave);
    auto more_first = [](const std::pair<size_t, uint32_t>& a,
                         const std::pair<size_t, uint32_t>& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    };
    std::partial_sort(picked_.begin(), picked_.begin() + ptrdiff_t(n), picked_.end(), more_first);
    picked_.resize(n);
  }

  // Decodes load->room_record and gives the room its structure: the stored grid (a BVH when the
  // room has none or it cannot be read, as a tracer visit does) or an Embree BVH. Thread-safe for
  // distinct rooms: it reads only the views taken before, and validated_ and the device are.
  Status Decode(RoomLoad* load) const {
    auto fresh = std::make_shared<LoadedRoomGeometry>();
    Room& room = fresh->room;
    CELLAR_RETURN_IF_ERROR(DecodeRoomRecord(load->room_record.bytes(), load->room_where, &room,
                                            validated_, &fresh->record_checksum));
    const VisitAccel va = StructureFor(room, load->waiting);
    bool grid = va.kind == AccelKind::kGrid;
    Status s;
    if (grid) {
      // Through the record, so that a grid already matched to this room record is not matched
      // again (LoadGridFromRecord with validated_).
      s = load->grid_status;
      if (s.ok() || s.IsNotFound()) {
        s = LoadGridFromRecord(s.ok() ? load->grid_record.bytes() : ByteView(), load->grid_where,
                               room, &fresh->accel, validated_, fresh->record_checksum);
      }
    } else {
      s = EmbreeRoomAccel::BuildSharing(*device_, &room, &fresh->accel, va.build);
    }
    if (!s.ok() && grid && o_.accel == AccelKind::kEmbree) {
      // No grid, or one that cannot be read (`cellar verify` reports it): the BVH, as a tracer
      // visit does.
      grid = false;
      load->fell_back = true;
      s = EmbreeRoomAccel::BuildSharing(*device_, &room, &fresh->accel, va.build);
    }
    CELLAR_RETURN_IF_ERROR(s);
    fresh->kind = grid ? AccelKind::kGrid : AccelKind::kEmbree;
    fresh->build = va.build;
    load->read_grid = grid;
    load->loaded = std::move(fresh);
    return Status::OK();
  }

  // Loads the picked rooms (a cached room is used when it carries the structure a fresh load
  // would take, so that the hits, hence the pairs, are those of a fresh load), then casts their
  // rays, room after room in the order picked.
  Status Visit() {
    loads_.clear();
    loads_.resize(picked_.size());
    for (size_t i = 0; i < picked_.size(); ++i) {
      RoomLoad& load = loads_[i];
      load.id = picked_[i].second;
      load.waiting = picked_[i].first;
      std::shared_ptr<const LoadedRoomGeometry> cached = cache_.Get(load.id);
      if (cached) {
        VisitAccel want = StructureFor(cached->room, load.waiting);
        // A room whose grid could not be read gets the BVH a fresh load falls back to.
        if (want.kind == AccelKind::kGrid && without_grid_.count(load.id) != 0) {
          want.kind = AccelKind::kEmbree;
        }
        if (AccelOf(*cached) == want) {
          load.loaded = std::move(cached);
          load.from_cache = true;
          continue;
        }
      }
      Status s = GetRoomRecord(txn_, t_, load.id, &load.room_record, &load.room_where);
      if (s.IsNotFound()) {
        return Status::NotFound("room " + std::to_string(load.id) + " does not exist");
      }
      CELLAR_RETURN_IF_ERROR(s);
      load.grid_status = GetRoomGridRecord(txn_, t_, load.id, &load.grid_record, &load.grid_where);
    }
    tbb::parallel_for(size_t(0), loads_.size(), [&](size_t i) {
      if (!loads_[i].from_cache) loads_[i].status = Decode(&loads_[i]);
    });
    for (RoomLoad& load : loads_) {
      CELLAR_RETURN_IF_ERROR(load.status);
      if (load.from_cache) continue;
      if (load.fell_back) without_grid_.insert(load.id);
      ++summary_->room_loads;
      summary_->grid_loads += load.read_grid ? 1 : 0;
      cache_.Put(load.id, load.loaded);
    }
    for (const RoomLoad& load : loads_) Cast(load.id, *load.loaded);
    return Status::OK();
  }

  // Casts the rays waiting in room `id` (loaded), and those that join its queue meanwhile.
  void Cast(uint32_t id, const LoadedRoomGeometry& loaded) {
    const Room& room = loaded.room;
    RoomAccel* accel = loaded.accel.get();
    // Rays aimed from a light of this room while its queue is worked join the queue: loop.
    while (true) {
      auto it = queues_.find(id);
      if (it == queues_.end()) break;
      rays_.swap(it->second);
      queues_.erase(it);
      // Pairs first (sequential: they aim new rays), then every ray's start in this room.
      starts_.resize(rays_.size());
      for (size_t i = 0; i < rays_.size(); ++i) {
        const LightRay& r = rays_[i];
        const Vec3d local = r.origin - room.origin;
        if (r.from == kNoRoom) {
          starts_[i] = {local.ToFloat(), kSurfaceEpsilon};
          continue;
        }
        starts_[i] = {PortalEntryPoint(room, r.from, local, r.dir, kSurfaceEpsilon), 0.0f};
        if (id != lights_[r.light].light.room &&
            pairs_.insert((uint64_t(id) << 32) | r.light).second) {
          Aim(r.light, id, room);
        }
      }
      hits_.assign(rays_.size(), std::nullopt);
      tbb::parallel_for(tbb::blocked_range<size_t>(0, rays_.size(), 256),
                        [&](const tbb::blocked_range<size_t>& range) {
                          for (size_t i = range.begin(); i != range.end(); ++i) {
                            hits_[i] =
                                accel->Intersect(starts_[i].origin, rays_[i].dir, starts_[i].t_near,
                                                 std::numeric_limits<float>::infinity());
                          }
                        });
      summary_->rays += rays_.size();
      for (size_t i = 0; i < rays_.size(); ++i) {
        const std::optional<RayHit>& hit = hits_[i];
        if (!hit || room.triangle_material[hit->triangle] != kPortalMaterial) continue;
        const int portal = room.PortalOfTriangle(hit->triangle);
        if (portal < 0 || rays_[i].crossings >= kMaxCrossings) continue;
        const Vec3f d = rays_[i].dir;
        const Vec3f o = starts_[i].origin;
        const Vec3d at = room.origin + Vec3d(o) + Vec3d(d * hit->t);
        LightRay next = rays_[i];
        next.origin = at;
        next.from = id;
        next.crossings++;
        queues_[room.portals[size_t(portal)].neighbour].push_back(next);
      }
      rays_.clear();
    }
  }

  struct Start {
    Vec3f origin;
    float t_near;
  };

  const Transaction& txn_;
  const BuildingTables& t_;
  const LightRayOptions& o_;
  LightRaySummary* summary_;
  ValidatedRooms* validated_;  // may be null
  // Declared after device_, so destroyed first: a cached BVH belongs to the device.
  std::unique_ptr<RayDevice> device_;
  RoomCache cache_;
  std::unordered_set<uint32_t> without_grid_;  // rooms whose grid was missing or unreadable
  std::vector<SourceLight> lights_;
  std::map<uint32_t, std::vector<LightRay>> queues_;  // rays waiting, by the room they are in
  std::unordered_set<uint64_t> pairs_;                // (room << 32) | light index
  std::vector<std::pair<size_t, uint32_t>> picked_;   // the wave: (rays waiting, room)
  std::vector<RoomLoad> loads_;                       // the wave's rooms, in the order picked
  std::vector<LightRay> rays_;                        // the rays being cast in the loaded room
  std::vector<Start> starts_;
  std::vector<std::optional<RayHit>> hits_;
  std::vector<double> areas_;
};

}  // namespace

Status TraceLightRays(const Transaction& txn, const BuildingTables& tables, uint32_t first_room,
                      uint32_t end_room, const LightRayOptions& options,
                      std::map<uint32_t, std::vector<VisibleLight>>* found,
                      LightRaySummary* summary, ValidatedRooms* validated) {
  if (options.samples_per_portal == 0) {
    return Status::InvalidArgument("light rays need at least 1 sample per portal");
  }
  RayPass pass(txn, tables, options, summary, validated);
  return pass.Run(first_room, end_room, found);
}

Status RunLightRayPass(BuildingDb& db, LightRayOptions options, LightRaySummary* summary,
                       ValidatedRooms* validated) {
  const auto start = std::chrono::steady_clock::now();
  const BuildingTables& t = db.tables();
  const uint32_t room_count = db.meta().room_count;
  LightRayProgress progress;
  std::vector<uint32_t> emitting(room_count, 0);
  {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
    Status s = ReadLightRayProgress(rt, t, &progress);
    if (s.IsNotFound()) return Status::OK();
    CELLAR_RETURN_IF_ERROR(s);
    if (progress.next_room >= room_count) return Status::OK();
    ScenePlan plan;
    CELLAR_RETURN_IF_ERROR(ComputeScenePlan(rt, t, room_count, &plan));
    for (const RoomPlan& r : plan.rooms) {
      if (r.id < room_count) emitting[r.id] = r.emitting_lights;
    }
  }
  options.samples_per_portal = progress.samples_per_portal;
  while (progress.next_room < room_count) {
    // Whole rooms, up to batch_lights emitting lights (at least one room).
    uint32_t end = progress.next_room, lights = 0;
    while (end < room_count &&
           (end == progress.next_room || lights + emitting[end] <= options.batch_lights)) {
      lights += emitting[end++];
    }
    std::map<uint32_t, std::vector<VisibleLight>> found;
    if (lights > 0) {
      ReadTransaction rt;
      CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
      CELLAR_RETURN_IF_ERROR(
          TraceLightRays(rt, t, progress.next_room, end, options, &found, summary, validated));
    }
    LightRayProgress next = progress;
    next.next_room = end;
    uint64_t added = 0;
    CELLAR_RETURN_IF_ERROR(db.env().Update([&](WriteTransaction& txn) -> Status {
      added = 0;  // the write may run again after the map grew
      for (const auto& [room, lights_found] : found) {
        std::vector<VisibleLight> list;
        CELLAR_RETURN_IF_ERROR(ReadLightVisibility(txn, t, room, &list));
        const size_t before = list.size();
        for (const VisibleLight& v : lights_found) {
          if (std::none_of(list.begin(), list.end(),
                           [&](const VisibleLight& k) { return k.light.id == v.light.id; })) {
            list.push_back(v);
          }
        }
        if (list.size() == before) continue;
        added += list.size() - before;
        std::sort(list.begin(), list.end(), [](const VisibleLight& a, const VisibleLight& b) {
          return a.light.id < b.light.id;
        });
        CELLAR_RETURN_IF_ERROR(WriteLightVisibility(txn, t, room, list));
      }
      return WriteLightRayProgress(txn, t, next);
    }));
    summary->pairs_added += added;
    summary->batches++;
    progress = next;
    if (options.progress) options.progress(progress.next_room, room_count);
  }
  summary->seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::OK();
}

}  // namespace cellar
