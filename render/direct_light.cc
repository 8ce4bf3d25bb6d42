#include "render/direct_light.h"

#include <cmath>

#include "accel/portal_entry.h"
#include "base/math.h"
#include "render/room_lights.h"

namespace cellar {
namespace {

// The first segment, from the probed point, ignores hits closer than this: a point given to a
// millimetre may lie that far behind its own surface (a wall measured by hand, a point on a
// faceted sphere placed on the true sphere), which must not shadow it.
constexpr float kPointTolerance = 1e-3f;

Vec3d Add(Vec3d a, Vec3d d, double t) { return {a.x + d.x * t, a.y + d.y * t, a.z + d.z * t}; }

}  // namespace

DirectLightTracer::DirectLightTracer(const ReadTransaction& txn, const BuildingTables& tables,
                                     AccelKind accel, uint32_t rect_samples)
    : txn_(txn), tables_(tables), accel_(accel), rect_samples_(rect_samples ? rect_samples : 1) {}

Status DirectLightTracer::Load(uint32_t id, LoadedRoom** out) {
  auto it = rooms_.find(id);
  if (it != rooms_.end()) {
    *out = it->second.get();
    return Status::OK();
  }
  if (!device_) CELLAR_RETURN_IF_ERROR(RayDevice::Create(&device_));
  auto lr = std::make_unique<LoadedRoom>();
  CELLAR_RETURN_IF_ERROR(ReadRoom(txn_, tables_, id, &lr->room));
  CELLAR_RETURN_IF_ERROR(LoadRoomAccel(accel_, *device_, txn_, tables_, lr->room, &lr->accel));
  CELLAR_RETURN_IF_ERROR(ReadRoomLights(txn_, tables_, id, lr->room, &lr->lights));
  *out = lr.get();
  rooms_[id] = std::move(lr);
  return Status::OK();
}

Status DirectLightTracer::Visible(uint32_t room, Vec3d from, Vec3d to, bool* visible,
                                  uint64_t* rays) {
  Vec3d d{to.x - from.x, to.y - from.y, to.z - from.z};
  const double dist = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  *visible = true;
  if (!(dist > 0)) return Status::OK();
  d = {d.x / dist, d.y / dist, d.z / dist};
  const Vec3f dir = d.ToFloat();
  // Stop short of the light so that a rect light's own panel does not occlude it.
  double remaining = dist * (1.0 - 1e-4) - 1e-4;
  Vec3d start = from;  // world: the probed point, then each portal's crossing point
  uint32_t previous = room;
  for (uint32_t crossing = 0; crossing <= kMaxShadowCrossings; ++crossing) {
    if (remaining <= kSurfaceEpsilon) return Status::OK();
    LoadedRoom* lr;
    CELLAR_RETURN_IF_ERROR(Load(room, &lr));
    const Vec3d local = start - lr->room.origin;
    Vec3f o = local.ToFloat();
    float t_near = kPointTolerance;
    if (crossing > 0) {
      // After a portal the ray starts inside this room, the portal behind it, and skips nothing:
      // from the crossing point itself, rounded (it may lie below the floor under a door or
      // beyond the portal's edge) and with kSurfaceEpsilon skipped, a ray crossing just above a
      // threshold passed under the floor. The light is `remaining` along dir from the crossing
      // point: the segment loses what the start moved along dir.
      o = PortalEntryPoint(lr->room, previous, local, dir, kSurfaceEpsilon);
      remaining -= double(Dot(o - local.ToFloat(), dir));
      if (remaining <= kSurfaceEpsilon) return Status::OK();  // the light sits on the portal
      t_near = 0;
    }
    ++*rays;
    if (remaining <= t_near) return Status::OK();
    const std::optional<RayHit> hit = lr->accel->Intersect(o, dir, t_near, float(remaining));
    if (!hit) return Status::OK();
    if (lr->room.triangle_material[hit->triangle] != kPortalMaterial) {
      *visible = false;
      return Status::OK();
    }
    const int portal = lr->room.PortalOfTriangle(hit->triangle);
    if (portal < 0) {
      *visible = false;
      return Status::OK();
    }
    start = Add(lr->room.origin + Vec3d(o), d, double(hit->t));
    remaining -= double(hit->t);
    previous = room;
    room = lr->room.portals[size_t(portal)].neighbour;
  }
  *visible = false;  // a degenerate building handing the ray back and forth
  return Status::OK();
}

Status DirectLightTracer::Irradiance(uint32_t room, Vec3d point, Vec3f normal, Vec3f* irradiance,
                                     uint64_t* shadow_rays) {
  uint64_t local_rays = 0;
  if (!shadow_rays) shadow_rays = &local_rays;
  *irradiance = {0, 0, 0};
  LoadedRoom* lr;
  CELLAR_RETURN_IF_ERROR(Load(room, &lr));
  // Copied: Visible may load rooms into rooms_ (a std::map: *lr stays valid, but keep it plain).
  const std::vector<RoomLight> lights = lr->lights;
  const Vec3d n{normal.x, normal.y, normal.z};
  double sum[3] = {0, 0, 0};
  for (size_t li = 0; li < lights.size(); ++li) {
    const Light& l = lights[li].light;
    const Vec3d corner = lights[li].origin + Vec3d(l.position);
    if (l.kind == LightKind::kPoint) {
      const Vec3d to = corner - point;
      const double d2 = to.x * to.x + to.y * to.y + to.z * to.z;
      if (!(d2 > 1e-12)) continue;
      const double cos_surface = (to.x * n.x + to.y * n.y + to.z * n.z) / std::sqrt(d2);
      if (!(cos_surface > 0)) continue;
      bool visible;
      CELLAR_RETURN_IF_ERROR(Visible(room, point, corner, &visible, shadow_rays));
      if (!visible) continue;
      const double g = cos_surface / (4 * kPi * d2);
      for (int c = 0; c < 3; ++c) sum[c] += double(l.power[c]) * g;
      continue;
    }
    if (l.kind == LightKind::kGoniometric) {
      // I(theta, phi) cos(theta_surface) / d^2, I = power * table / table total.
      if (!l.intensity) continue;
      const Vec3d to = corner - point;
      const double d2 = to.x * to.x + to.y * to.y + to.z * to.z;
      if (!(d2 > 1e-12)) continue;
      const double dist = std::sqrt(d2);
      const double cos_surface = (to.x * n.x + to.y * n.y + to.z * n.z) / dist;
      if (!(cos_surface > 0)) continue;
      const Vec3f out{float(-to.x / dist), float(-to.y / dist), float(-to.z / dist)};
      const double i = l.intensity->Intensity(WorldToLuminaire(out, l.edge_u, l.edge_v));
      if (!(i > 0)) continue;
      bool visible;
      CELLAR_RETURN_IF_ERROR(Visible(room, point, corner, &visible, shadow_rays));
      if (!visible) continue;
      const double g = i * cos_surface / (l.intensity->total() * d2);
      for (int c = 0; c < 3; ++c) sum[c] += double(l.power[c]) * g;
      continue;
    }
    const Vec3f ln = Cross(l.edge_u, l.edge_v);
    const double len = Length(ln);
    if (!(len > 0)) continue;  // a degenerate rectangle emits nothing
    const Vec3d light_n{ln.x / len, ln.y / len, ln.z / len};
    const uint32_t m = rect_samples_;
    double g = 0;
    for (uint32_t i = 0; i < m; ++i) {
      for (uint32_t j = 0; j < m; ++j) {
        const double fu = (i + 0.5) / m, fv = (j + 0.5) / m;
        const Vec3d p{corner.x + l.edge_u.x * fu + l.edge_v.x * fv,
                      corner.y + l.edge_u.y * fu + l.edge_v.y * fv,
                      corner.z + l.edge_u.z * fu + l.edge_v.z * fv};
        const Vec3d to = p - point;
        const double d2 = to.x * to.x + to.y * to.y + to.z * to.z;
        if (!(d2 > 1e-12)) continue;
        const double dist = std::sqrt(d2);
        const double cos_surface = (to.x * n.x + to.y * n.y + to.z * n.z) / dist;
        const double cos_light = -(to.x * light_n.x + to.y * light_n.y + to.z * light_n.z) / dist;
        if (!(cos_surface > 0) || !(cos_light > 0)) continue;
        bool visible;
        CELLAR_RETURN_IF_ERROR(Visible(room, point, p, &visible, shadow_rays));
        if (visible) g += cos_surface * cos_light / d2;
      }
    }
    g /= kPi * double(m) * double(m);
    for (int c = 0; c < 3; ++c) sum[c] += double(l.power[c]) * g;
  }
  *irradiance = {float(sum[0]), float(sum[1]), float(sum[2])};
  return Status::OK();
}

}  // namespace cellar
