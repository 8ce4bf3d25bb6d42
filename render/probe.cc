#include "render/probe.h"

#include <cstdio>
#include <optional>

#include "render/direct_light.h"
#include "render/photon_map.h"

namespace cellar {
namespace {

std::string Format(Vec3d v) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "(%.3f, %.3f, %.3f)", v.x, v.y, v.z);
  return buf;
}

}  // namespace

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
    if (!inside) {
      return Status::InvalidArgument(
          "point " + std::to_string(i + 1) + " " + Format(points[i].position) +
          " is outside room " + std::to_string(room_id) + " '" + room.name + "' (bounds " +
          Format(room.origin + Vec3d(b.lo)) + " to " + Format(room.origin + Vec3d(b.hi)) + ")");
    }
    out[i].point = points[i];
    out[i].local = local.ToFloat();
  }
  // The light visibility and the photon maps come from the trace: a finished one, or a preview.
  if (!options.preview) {
    TraceState trace;
    CELLAR_RETURN_IF_ERROR(ReadTraceState(txn, t, rooms, &trace));
    CELLAR_RETURN_IF_ERROR(RequireFinishedTrace(trace, db.path(), "cellar probe"));
  }
  CELLAR_RETURN_IF_ERROR(CheckRoomMaps(txn, t, room_id, db.path(), options.preview));

  std::vector<PhotonNode> fallback, caustic_fallback;
  PhotonMapView view, caustic_view;
  Status s = ReadPhotonMap(txn, t, room_id, &fallback, &view);
  if (s.IsNotFound()) {
    // `cellar maps` gives no map to a room without impacts: once any map exists, that is a
    // room no photon reached (irradiance zero), not a missing step.
    uint64_t maps = 0;
    CELLAR_RETURN_IF_ERROR(txn.Count(t.maps, &maps));
    if (maps == 0) {
      return Status::NotFound("room " + std::to_string(room_id) +
                              " has no photon map: run `cellar trace " + db.path() +
                              "` and `cellar maps " + db.path() + "` first");
    }
    view = PhotonMapView();
  } else {
    CELLAR_RETURN_IF_ERROR(s);
  }
  const PhotonMap map(view);
  // Caustic photons (light, mirrors, diffuse surface) are in the room's caustic map, when it has
  // one, and in no other: their estimate is added to the indirect part.
  s = ReadCausticMap(txn, t, room_id, &caustic_fallback, &caustic_view);
  if (!s.ok() && !s.IsNotFound()) return s;
  const PhotonMap caustics = s.ok() ? PhotonMap(caustic_view) : PhotonMap();

  IrradianceEstimator estimator(options.irradiance);
  std::optional<DirectLightTracer> rays;
  if (options.direct == DirectMethod::kRays) {
    rays.emplace(txn, t, options.accel, options.rect_light_samples);
  }
  for (ProbeResult& r : out) {
    r.photons = estimator.Estimate(map, r.local, r.point.normal);
    if (caustics.size() > 0) {
      const Irradiance c = estimator.Estimate(caustics, r.local, r.point.normal);
      r.photons.indirect += c.indirect;
      r.photons.direct += c.direct;  // zero: every caustic photon was reflected
      r.photons.total += c.total;
    }
    r.direct = r.photons.direct;
    r.indirect = r.photons.indirect;
    if (rays) {
      CELLAR_RETURN_IF_ERROR(
          rays->Irradiance(room_id, r.point.position, r.point.normal, &r.direct, &r.shadow_rays));
    }
    r.total = r.direct + r.indirect;
  }
  *results = std::move(out);
  return Status::OK();
}

}  // namespace cellar
