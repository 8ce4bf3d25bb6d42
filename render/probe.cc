#include "render/probe.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <optional>

#include "accel/portal_entry.h"
#include "accel/room_accel.h"
#include "base/math.h"
#include "base/mix.h"
#include "render/direct_light.h"
#include "render/photon_map.h"
#include "render/portal_gather.h"

namespace cellar {
namespace {

std::string Format(Vec3d v) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "(%.3f, %.3f, %.3f)", v.x, v.y, v.z);
  return buf;
}

// A room loaded for hemisphere gathering: its geometry and acceleration structure, its maps and
// its portal neighbours' maps viewed in the probe's read transaction.
struct GatherRoom {
  Room room;
  std::unique_ptr<RoomAccel> accel;
  PhotonMap map, caustics;
  std::vector<PortalNeighbour> neighbours;
  PhotonMapMemory fallback, caustic_fallback;
  std::deque<PhotonMapMemory> neighbour_fallbacks;
  std::vector<float> caustic_bandwidth;  // of each caustic photon (CausticBandwidth)
};

// The caustic bandwidths of g's caustic map, as the renderer computes them at a room visit.
void PrepareCaustics(const ProbeOptions& o, GatherRoom* g, std::vector<FoundPhoton>* scratch) {
  g->caustic_bandwidth.assign(g->caustics.size(), 0.0f);
  for (size_t i = 0; i < g->caustics.size(); ++i) {
    g->caustic_bandwidth[i] = CausticBandwidth(g->caustics, i, o.caustic_k_nearest,
                                               o.caustic_max_radius, scratch->data());
  }
}

// The caustic map's irradiance at x, the renderer's estimate (render/portal_gather.h).
Vec3f CausticPart(const GatherRoom& g, const ProbeOptions& o, Vec3f x, Vec3f n,
                  std::vector<FoundPhoton>* scratch) {
  if (g.caustics.size() == 0) return {0, 0, 0};
  return CausticIrradiance(g.caustics, g.caustic_bandwidth.data(), o.caustic_max_radius,
                           CausticCap(o.caustic_k_nearest), x, n, scratch->data());
}

// Scratch for PrepareCaustics and CausticPart.
std::vector<FoundPhoton> CausticScratch(const ProbeOptions& o) {
  return std::vector<FoundPhoton>(
      std::max<size_t>(CausticCap(o.caustic_k_nearest), size_t(o.caustic_k_nearest) + 1));
}

// A gather ray waiting for a room: from `origin` (world), crossing into the room from `from_room`
// (or starting there, from == the room itself, at a probed point).
struct GatherRay {
  Vec3d origin;
  Vec3f dir;
  Vec3f weight;  // pi / N times the mirrors' reflectances met so far
  uint32_t point = 0;
  uint32_t from_room = 0;
  uint32_t depth = 0;
  bool entered = false;  // crossed a portal: starts at the portal's entry point
};

inline float UnitFloat(uint64_t bits) { return float(bits >> 40) * 0x1p-24f; }  // [0, 1)

// Direction j of N about `n`, cosine-distributed: stratified over a m x m grid (m = floor(sqrt N))
// for the first m^2 rays, jittered by a hash of (seed, point, j); the rest unstratified.
Vec3f GatherDirection(Vec3f n, uint64_t seed, uint32_t point, uint32_t j, uint32_t rays) {
  const uint64_t h = SplitMix64Next(seed ^ SplitMix64Next((uint64_t(point) << 32) | j));
  float u1 = UnitFloat(h), u2 = UnitFloat(SplitMix64Next(h));
  const uint32_t m = uint32_t(std::sqrt(double(rays)));
  if (m > 0 && j < m * m) {
    u1 = (float(j % m) + u1) / float(m);
    u2 = (float(j / m) + u2) / float(m);
  }
  const float r = std::sqrt(u1), phi = 2.0f * kPiF * u2;
  const float z = std::sqrt(std::max(0.0f, 1.0f - u1));
  Vec3f t, b;
  OrthonormalBasis(n, &t, &b);
  return Normalize(t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + n * z);
}

Status LoadGatherRoom(const ReadTransaction& txn, const BuildingTables& t, uint32_t id,
                      const ProbeOptions& o, RayDevice& device, std::map<uint32_t, Vec3d>* origins,
                      GatherRoom* g) {
  CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t, id, &g->room));
  CELLAR_RETURN_IF_ERROR(LoadRoomAccel(o.accel, device, txn, t, g->room, &g->accel));
  PhotonMapView view;
  Status s = ReadPhotonMap(txn, t, id, &g->fallback, &view);
  if (s.ok()) {
    g->map = PhotonMap(view);
  } else if (!s.IsNotFound()) {
    return s;
  }
  s = ReadCausticMap(txn, t, id, &g->caustic_fallback, &view);
  if (s.ok()) {
    g->caustics = PhotonMap(view);
  } else if (!s.IsNotFound()) {
    return s;
  }
  std::vector<FoundPhoton> scratch = CausticScratch(o);
  PrepareCaustics(o, g, &scratch);
  if (o.through_portals) {
    CELLAR_RETURN_IF_ERROR(ReadPortalNeighbours(txn, t, g->room, origins, nullptr, &g->neighbours));
    CELLAR_RETURN_IF_ERROR(ViewNeighbourMaps(txn, t, &g->neighbours, &g->neighbour_fallbacks));
  }
  return Status::OK();
}

// The radiance a diffuse surface at x (normal n facing the arriving ray) reflects, from the photon
// maps: albedo / pi times the irradiance estimate (every bounce, through portals) plus the caustic
// map's (the renderer's sample-point estimate, the room's own caustic photons).
Vec3f MapRadiance(GatherRoom& g, PortalGather* gather, const ProbeOptions& o, const Material& m,
                  Vec3f x, Vec3f n, std::vector<FoundPhoton>* caustic_scratch) {
  if (!(MaxComponent(m.albedo) > 0)) return {0, 0, 0};
  Vec3f e = EstimateThroughPortals(gather, o.irradiance, g.map, g.neighbours,
                                   PortalGather::Maps::kGlobal, x, n)
                .total;
  e += CausticPart(g, o, x, n, caustic_scratch);
  return m.albedo * e / kPiF;
}

// Hemisphere gathering for a set of points, room by room: the rays of the room with the most
// waiting are traced next; at most kCachedRooms rooms stay loaded.
class Gatherer {
 public:
  Gatherer(const ReadTransaction& txn, const BuildingTables& t, const ProbeOptions& o,
           RayDevice& device)
      : txn_(txn),
        t_(t),
        o_(o),
        device_(device),
        gather_(o.irradiance.k),
        caustic_scratch_(CausticScratch(o)) {}

  // Adds each ray's radiance times its weight to (*sums)[ray.point], its segments to
  // (*segments)[ray.point].
  Status Run(uint32_t room, std::vector<GatherRay> rays, std::vector<Vec3d>* sums,
             std::vector<double>* squares, std::vector<uint64_t>* segments) {
    squares_ = squares;
    std::map<uint32_t, std::vector<GatherRay>> waiting;
    waiting[room] = std::move(rays);
    while (!waiting.empty()) {
      auto best = waiting.begin();
      for (auto it = waiting.begin(); it != waiting.end(); ++it) {
        if (it->second.size() > best->second.size()) best = it;
      }
      const uint32_t id = best->first;
      std::vector<GatherRay> batch = std::move(best->second);
      waiting.erase(best);
      GatherRoom* g = nullptr;
      CELLAR_RETURN_IF_ERROR(Load(id, &g));
      for (const GatherRay& r : batch) Trace(*g, r, &waiting, sums, segments);
    }
    return Status::OK();
  }

  Status Load(uint32_t id, GatherRoom** out) {
    auto it = rooms_.find(id);
    if (it == rooms_.end()) {
      if (rooms_.size() >= kCachedRooms) rooms_.erase(rooms_.begin());
      auto g = std::make_unique<GatherRoom>();
      CELLAR_RETURN_IF_ERROR(LoadGatherRoom(txn_, t_, id, o_, device_, &origins_, g.get()));
      it = rooms_.emplace(id, std::move(g)).first;
    }
    *out = it->second.get();
    return Status::OK();
  }

 private:
  static constexpr size_t kCachedRooms = 4;

  void Trace(GatherRoom& g, GatherRay r, std::map<uint32_t, std::vector<GatherRay>>* waiting,
             std::vector<Vec3d>* sums, std::vector<uint64_t>* segments) {
    const Room& room = g.room;
    const Vec3d local = r.origin - room.origin;
    Vec3f o = local.ToFloat();
    float t_near = kSurfaceEpsilon;
    if (r.entered) {
      o = PortalEntryOnRay(room, r.from_room, local, r.dir, kSurfaceEpsilon);
      t_near = 0;
    }
    Vec3f d = r.dir;
    for (;;) {
      ++(*segments)[r.point];
      const std::optional<RayHit> hit = g.accel->Intersect(o, d, t_near, INFINITY);
      if (!hit) return;
      const Vec3f x = o + d * hit->t;
      const uint16_t material = room.triangle_material[hit->triangle];
      if (material == kPortalMaterial) {
        const int portal = room.PortalOfTriangle(hit->triangle);
        if (portal < 0 || r.depth >= o_.max_depth) return;
        GatherRay next = r;
        next.origin = room.origin + Vec3d(x);
        next.dir = d;
        next.from_room = room.id;
        next.depth = r.depth + 1;
        next.entered = true;
        (*waiting)[room.portals[portal].neighbour].push_back(next);
        return;
      }
      const Material& m = room.materials[material];
      const Vec3f n = Dot(hit->normal, d) > 0 ? -hit->normal : hit->normal;
      if (m.kind == MaterialKind::kMirror) {
        if (r.depth >= o_.max_depth) return;
        r.weight *= m.albedo;
        if (!(MaxComponent(r.weight) > 0)) return;
        d = Normalize(d - n * (2.0f * Dot(d, n)));
        o = x;
        t_near = kSurfaceEpsilon;
        ++r.depth;
        continue;
      }
      const Vec3f l = r.weight * MapRadiance(g, &gather_, o_, m, x, n, &caustic_scratch_);
      Vec3d& sum = (*sums)[r.point];
      sum = sum + Vec3d(l);
      const double y = Dot(kLuminousWeights, l);
      (*squares_)[r.point] += y * y;
      return;
    }
  }

  const ReadTransaction& txn_;
  const BuildingTables& t_;
  const ProbeOptions& o_;
  RayDevice& device_;
  PortalGather gather_;
  std::vector<FoundPhoton> caustic_scratch_;
  std::map<uint32_t, Vec3d> origins_;
  std::map<uint32_t, std::unique_ptr<GatherRoom>> rooms_;
  std::vector<double>* squares_ = nullptr;
};

// Whether a surface (not a portal) lies within kOnSurface behind p (or 1 mm in front of it).
bool OnSurface(const GatherRoom& g, Vec3f p, Vec3f n) {
  const std::optional<RayHit> hit = g.accel->Intersect(p + n * 1e-3f, -n, 0, 1e-3f + kOnSurface);
  return hit && g.room.triangle_material[hit->triangle] != kPortalMaterial;
}

// Whether p lies inside a closed solid of the room (furniture): a ray from p crosses the room's
// closed surfaces (portals included) an odd number of times from free space, an even number from
// inside a solid. The majority of three directions, so that one ray through an edge does not
// decide.
bool InsideSolid(const GatherRoom& g, Vec3f p) {
  static const Vec3f kDirs[3] = {Normalize(Vec3f{0.31f, 0.52f, 0.79f}),
                                 Normalize(Vec3f{-0.67f, 0.21f, -0.41f}),
                                 Normalize(Vec3f{0.13f, -0.83f, 0.29f})};
  int even = 0;
  for (const Vec3f& d : kDirs) {
    int crossings = 0;
    float t = 0;
    for (int i = 0; i < 100000; ++i) {
      const std::optional<RayHit> hit = g.accel->Intersect(p, d, t, INFINITY);
      if (!hit) break;
      ++crossings;
      t = hit->t + 1e-5f * std::max(1.0f, hit->t);
    }
    even += crossings % 2 == 0;
  }
  return even >= 2;
}

}  // namespace

const char* IndirectMethodName(IndirectMethod m) {
  switch (m) {
    case IndirectMethod::kAuto:
      return "auto";
    case IndirectMethod::kPhotons:
      return "photons";
    case IndirectMethod::kGather:
      return "gather";
  }
  return "?";
}

Status ParseIndirectMethod(const std::string& name, IndirectMethod* m) {
  for (IndirectMethod v :
       {IndirectMethod::kAuto, IndirectMethod::kPhotons, IndirectMethod::kGather}) {
    if (name == IndirectMethodName(v)) {
      *m = v;
      return Status::OK();
    }
  }
  return Status::InvalidArgument("--indirect takes auto, photons or gather, not '" + name + "'");
}

const char* PointProblemName(PointProblem p) {
  switch (p) {
    case PointProblem::kNone:
      return "";
    case PointProblem::kOutsideRoom:
      return "outside the room";
    case PointProblem::kInsideSolid:
      return "inside a solid";
  }
  return "?";
}

const char* DirectMethodName(DirectMethod m) {
  return m == DirectMethod::kRays ? "rays" : "photons";
}

Status ParseDirectMethod(const std::string& name, DirectMethod* m) {
  if (name == "photons") {
    *m = DirectMethod::kPhotons;
  } else if (name == "rays") {
    *m = DirectMethod::kRays;
  } else {
    return Status::InvalidArgument("--direct takes photons or rays, not '" + name + "'");
  }
  return Status::OK();
}

Status ProbeRoom(BuildingDb& db, uint32_t room_id, const std::vector<ProbePoint>& points,
                 const ProbeOptions& options, std::vector<ProbeResult>* results) {
  CELLAR_RETURN_IF_ERROR(CheckIrradianceOptions(options.irradiance));
  if (options.gather_rays == 0 || options.gather_rays > kMaxGatherRays) {
    return Status::InvalidArgument("--gather-rays must be in [1, " +
                                   std::to_string(kMaxGatherRays) + "], not " +
                                   std::to_string(options.gather_rays));
  }
  if (options.caustic_k_nearest == 0 || options.caustic_k_nearest > kMaxIrradianceK) {
    return Status::InvalidArgument("caustic k must be in [1, " + std::to_string(kMaxIrradianceK) +
                                   "], not " + std::to_string(options.caustic_k_nearest));
  }
  if (!(options.caustic_max_radius > 0) || !std::isfinite(options.caustic_max_radius)) {
    return Status::InvalidArgument("caustic radius must be a positive number of metres");
  }
  const uint32_t rooms = db.meta().room_count;
  if (room_id >= rooms) {
    return Status::NotFound("room " + std::to_string(room_id) +
                            " does not exist (the building has " + std::to_string(rooms) +
                            " rooms)");
  }
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  const BuildingTables& t = db.tables();
  Room room;
  CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t, room_id, &room));

  // Every point inside the room's bounds (in double, before any float conversion).
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  const double slack = options.bounds_slack;
  std::vector<ProbeResult> out(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec3d local = points[i].position - room.origin;
    const bool inside = !b.Empty() && local.x >= b.lo.x - slack && local.x <= b.hi.x + slack &&
                        local.y >= b.lo.y - slack && local.y <= b.hi.y + slack &&
                        local.z >= b.lo.z - slack && local.z <= b.hi.z + slack;
    out[i].point = points[i];
    out[i].local = local.ToFloat();
    if (!inside) {
      if (options.mark_bad_points) {
        out[i].problem = PointProblem::kOutsideRoom;
        continue;
      }
      return Status::InvalidArgument(
          "point " + std::to_string(i + 1) + " " + Format(points[i].position) +
          " is outside room " + std::to_string(room_id) + " '" + room.name + "' (bounds " +
          Format(room.origin + Vec3d(b.lo)) + " to " + Format(room.origin + Vec3d(b.hi)) + ")");
    }
  }
  // The light visibility and the photon maps come from the trace: a finished one, or a preview.
  if (!options.preview) {
    TraceState trace;
    CELLAR_RETURN_IF_ERROR(ReadTraceState(txn, t, rooms, &trace));
    CELLAR_RETURN_IF_ERROR(RequireFinishedTrace(trace, db.path(), "cellar probe"));
  }
  CELLAR_RETURN_IF_ERROR(CheckRoomMaps(txn, t, room_id, db.path(), options.preview));
  uint64_t maps = 0;
  CELLAR_RETURN_IF_ERROR(txn.Count(t.maps, &maps));
  if (maps == 0) {
    // `cellar maps` gives no map to a room without impacts: once any map exists, that is a
    // room no photon reached (irradiance zero), not a missing step.
    return Status::NotFound("room " + std::to_string(room_id) +
                            " has no photon map: run `cellar trace " + db.path() +
                            "` and `cellar maps " + db.path() + "` first");
  }

  // The room with its maps and its neighbours' (and, for auto and gather, its geometry).
  std::unique_ptr<RayDevice> device;
  const bool need_geometry = options.indirect != IndirectMethod::kPhotons;
  if (need_geometry) CELLAR_RETURN_IF_ERROR(RayDevice::Create(&device));
  GatherRoom home;
  std::map<uint32_t, Vec3d> origins;
  if (need_geometry) {
    CELLAR_RETURN_IF_ERROR(LoadGatherRoom(txn, t, room_id, options, *device, &origins, &home));
  } else {
    // Maps only: LoadGatherRoom without the geometry.
    home.room = room;
    PhotonMapView view;
    Status s = ReadPhotonMap(txn, t, room_id, &home.fallback, &view);
    if (s.ok()) {
      home.map = PhotonMap(view);
    } else if (!s.IsNotFound()) {
      return s;
    }
    // Caustic photons (light, mirrors, diffuse surface) are in the room's caustic map, when it
    // has one, and in no other: their estimate is added to the indirect part.
    s = ReadCausticMap(txn, t, room_id, &home.caustic_fallback, &view);
    if (s.ok()) {
      home.caustics = PhotonMap(view);
    } else if (!s.IsNotFound()) {
      return s;
    }
    if (options.through_portals) {
      CELLAR_RETURN_IF_ERROR(
          ReadPortalNeighbours(txn, t, room, &origins, nullptr, &home.neighbours));
      CELLAR_RETURN_IF_ERROR(
          ViewNeighbourMaps(txn, t, &home.neighbours, &home.neighbour_fallbacks));
    }
  }
  std::vector<FoundPhoton> caustic_scratch = CausticScratch(options);
  if (!need_geometry) PrepareCaustics(options, &home, &caustic_scratch);  // else LoadGatherRoom's

  // Which points gather, and the points inside furniture.
  for (size_t i = 0; i < out.size(); ++i) {
    ProbeResult& r = out[i];
    if (r.problem != PointProblem::kNone) continue;
    r.gathered =
        options.indirect == IndirectMethod::kGather ||
        (options.indirect == IndirectMethod::kAuto && !OnSurface(home, r.local, r.point.normal));
    if (r.gathered && InsideSolid(home, r.local)) {
      if (options.mark_bad_points) {
        r.problem = PointProblem::kInsideSolid;
        r.gathered = false;
        continue;
      }
      return Status::InvalidArgument("point " + std::to_string(i + 1) + " " +
                                     Format(r.point.position) + " is inside a solid of room " +
                                     std::to_string(room_id) + " '" + room.name + "'");
    }
  }

  PortalGather gather(options.irradiance.k);
  std::optional<DirectLightTracer> rays;
  auto direct_rays = [&]() -> DirectLightTracer& {
    if (!rays) rays.emplace(txn, t, options.accel, options.rect_light_samples);
    return *rays;
  };
  for (ProbeResult& r : out) {
    if (r.problem != PointProblem::kNone || r.gathered) continue;
    r.photons = EstimateThroughPortals(&gather, options.irradiance, home.map, home.neighbours,
                                       PortalGather::Maps::kGlobal, r.local, r.point.normal);
    // Every caustic photon was reflected: indirect light.
    r.caustic = CausticPart(home, options, r.local, r.point.normal, &caustic_scratch);
    r.photons.indirect += r.caustic;
    r.photons.total += r.caustic;
    r.direct = r.photons.direct;
    r.indirect = r.photons.indirect;
    if (options.direct == DirectMethod::kRays) {
      CELLAR_RETURN_IF_ERROR(direct_rays().Irradiance(room_id, r.point.position, r.point.normal,
                                                      &r.direct, &r.shadow_rays));
    }
    r.total = r.direct + r.indirect;
  }

  // Hemisphere gathering, in chunks of points of at most kGatherChunkRays rays.
  constexpr uint64_t kGatherChunkRays = 1u << 20;
  std::vector<size_t> gathered;
  for (size_t i = 0; i < out.size(); ++i) {
    if (out[i].gathered) gathered.push_back(i);
  }
  if (!gathered.empty()) {
    Gatherer gatherer(txn, t, options, *device);
    const size_t chunk = std::max<size_t>(1, kGatherChunkRays / options.gather_rays);
    const float weight = kPiF / float(options.gather_rays);
    for (size_t c0 = 0; c0 < gathered.size(); c0 += chunk) {
      const size_t c1 = std::min(gathered.size(), c0 + chunk);
      std::vector<GatherRay> initial;
      initial.reserve((c1 - c0) * options.gather_rays);
      for (size_t c = c0; c < c1; ++c) {
        const ProbeResult& r = out[gathered[c]];
        for (uint32_t j = 0; j < options.gather_rays; ++j) {
          GatherRay g;
          g.origin = r.point.position;
          g.dir = GatherDirection(r.point.normal, options.seed, uint32_t(gathered[c]), j,
                                  options.gather_rays);
          g.weight = {weight, weight, weight};
          g.point = uint32_t(c - c0);
          g.from_room = room_id;
          initial.push_back(g);
        }
      }
      std::vector<Vec3d> sums(c1 - c0);
      std::vector<double> squares(c1 - c0, 0);
      std::vector<uint64_t> segments(c1 - c0, 0);
      CELLAR_RETURN_IF_ERROR(gatherer.Run(room_id, std::move(initial), &sums, &squares, &segments));
      for (size_t c = c0; c < c1; ++c) {
        ProbeResult& r = out[gathered[c]];
        r.indirect = sums[c - c0].ToFloat();
        r.gather_segments = segments[c - c0];
        // Each ray's value is X_j = N s_j (s_j its term of the sum E = mean of X): the sample
        // variance of X is N (N sum s_j^2 - E^2) / (N - 1), and E's variance that over N.
        const double n = options.gather_rays, e = Dot(kLuminousWeights, r.indirect);
        const double var = n > 1 ? std::max(0.0, n * squares[c - c0] - e * e) / (n - 1) : 0;
        r.gather_std_error = float(std::sqrt(var));
        CELLAR_RETURN_IF_ERROR(direct_rays().Irradiance(room_id, r.point.position, r.point.normal,
                                                        &r.direct, &r.shadow_rays));
        r.total = r.direct + r.indirect;
      }
    }
  }
  *results = std::move(out);
  return Status::OK();
}

}  // namespace cellar
