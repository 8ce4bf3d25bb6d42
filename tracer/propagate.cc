#include "tracer/propagate.h"

#include <algorithm>
#include <cmath>

#include "accel/portal_entry.h"
#include "tracer/random.h"
#include "tracer/sampling.h"

namespace cellar {
namespace {

// A portal hit closer than this (metres) means the photon starts on the portal's plane. Float
// noise of a point on a plane a few metres from the origin is below 1e-6 m.
constexpr float kOnPortalPlane = 1e-5f;

// A photon in flight, in room-local coordinates.
struct Photon {
  Vec3f origin, dir, power;
  uint64_t path_id;
  PathKey key{0, 0};  // PathKey(seed, path_id): the start of every event's random numbers
  uint32_t bounce;
  bool primary;  // not reflected yet
  bool caustic;  // reflected, and only by mirrors: its next diffuse impact is caustic
};

void StoreImpact(const Photon& p, Vec3f position, Vec3f normal, ChunkResult* out) {
  PhotonImpact imp;
  imp.position[0] = position.x;
  imp.position[1] = position.y;
  imp.position[2] = position.z;
  EncodeRgbe(p.power, imp.power);
  EncodeDirection(p.dir, &imp.theta, &imp.phi);
  imp.kd_axis = p.caustic ? uint8_t(kKdLeaf | kImpactCausticFlag) : kKdLeaf;
  imp.bounce = uint8_t(std::min<uint32_t>(p.bounce, 255));
  EncodeOctahedral(normal, imp.normal);
  out->impacts.push_back(imp);
  ChunkCounters& c = out->counters;
  c.impacts++;
  c.caustic_impacts += p.caustic ? 1 : 0;
  c.stored_power[0] += p.power.x;
  c.stored_power[1] += p.power.y;
  c.stored_power[2] += p.power.z;
  c.bounce_histogram[std::min<uint32_t>(p.bounce, kBounceHistogramSize - 1)]++;
}

// Where a photon reflected at origin + t dir, off a surface whose normal n faces the side it came
// from, starts again: `offset` off the surface on that side, and inside every other surface near
// the hit. The hit point o + d t rounded to float can lie a few ulps beyond a face that meets this
// one at an edge (a wall under the ceiling, 3 m from the room's origin, where a float's spacing is
// 2.4e-7 m; the floor by the end wall of a 157 m corridor, where it is 1.5e-5 m), and an offset
// along this surface's normal runs parallel to that face: from there the photon would start
// outside the room and escape. The segment the ray crossed before the hit holds no surface, so
// the point `offset` before the hit, moved `offset` along n, is inside every face by more than
// the rounding of the hit (a few ulps); a segment shorter than two offsets restarts from its own
// start, which is inside. In float: a version in double with rounding towards the origin gave the
// same escapes (none) and cost 16% of bench_tracer's BM_TraceRoom, the dependency chain of each
// bounce being longer.
Vec3f RestartPoint(Vec3f origin, Vec3f dir, float t, Vec3f n, float offset) {
  if (t < 2 * offset) return origin;  // the new direction leaves the surface just behind it
  return origin + dir * (t - offset) + n * offset;
}

// Counts a path that ends here after `hits` surface interactions.
void EndPath(uint64_t* ended, uint32_t hits, ChunkCounters* c) {
  ++*ended;
  c->path_hits_histogram[std::min<uint32_t>(hits, kPathHitsHistogramSize - 1)]++;
}

// A photon between two casts: the ray it casts next.
struct Lane {
  Photon p;
  float t_near = 0.0f;
  // The photon hit a portal at t = portal_t < kOnPortalPlane, on the portal's plane, and this
  // cast looks past it (t_near = portal_t + kOnPortalPlane); negative otherwise.
  float portal_t = -1.0f;
  uint32_t portal_triangle = 0;
};

// Hands `p` to the room behind the portal triangle it hit at distance t.
void LeaveThroughPortal(const RoomContext& ctx, const Photon& p, float t, uint32_t triangle,
                        ChunkResult* out) {
  const Room& room = *ctx.room;
  const int portal = room.PortalOfTriangle(triangle);
  const uint32_t to = portal >= 0 ? room.portals[size_t(portal)].neighbour : room.id;
  const Vec3f local = p.origin + p.dir * t;
  OutgoingPhoton o;
  o.to_room = to;
  o.light_id = uint32_t(p.path_id >> 32);
  o.photon.position[0] = room.origin.x + double(local.x);
  o.photon.position[1] = room.origin.y + double(local.y);
  o.photon.position[2] = room.origin.z + double(local.z);
  o.photon.direction[0] = p.dir.x;
  o.photon.direction[1] = p.dir.y;
  o.photon.direction[2] = p.dir.z;
  o.photon.power[0] = p.power.x;
  o.photon.power[1] = p.power.y;
  o.photon.power[2] = p.power.z;
  o.photon.path_id = p.path_id;
  o.photon.bounce = uint16_t(std::min<uint32_t>(p.bounce, 0xFFFF));
  o.photon.flags = uint16_t((p.primary ? kPendingPrimary : 0) | (p.caustic ? kPendingCaustic : 0));
  o.photon.from_room = room.id;
  out->outgoing.push_back(o);
  out->counters.portal_out++;
}

// What the cast of `l` found: stores the impact, reflects or ends the path. True when the photon
// goes on (l then holds its next ray), false when its path ended in this room or left it.
bool Advance(const RoomContext& ctx, Lane& l, const std::optional<RayHit>& hit, ChunkResult* out) {
  const Room& room = *ctx.room;
  ChunkCounters& c = out->counters;
  Photon& p = l.p;
  if (l.portal_t >= 0.0f) {
    // Looking past a portal hit on the portal's plane (a light in the doorway, a reflection on
    // the threshold), which a photon hits at t ~ 0 whichever way it heads. Heading into the
    // neighbour it has none of this room's surfaces ahead (they lie on this side of the portal);
    // heading back into this room it has: then it stays here, as if the portal were not there,
    // and what this cast found is its hit. Without this it was handed to the neighbour, which
    // found nothing ahead and lost it as escaped.
    const float portal_t = l.portal_t;
    l.portal_t = -1.0f;
    if (!hit || room.triangle_material[hit->triangle] == kPortalMaterial) {
      LeaveThroughPortal(ctx, p, portal_t, l.portal_triangle, out);
      return false;
    }
  }
  if (!hit) {
    EndPath(&c.escaped, p.bounce, &c);
    return false;
  }
  const uint16_t material = room.triangle_material[hit->triangle];
  if (material == kPortalMaterial) {
    if (hit->t < kOnPortalPlane) {
      l.portal_t = hit->t;
      l.portal_triangle = hit->triangle;
      l.t_near = hit->t + kOnPortalPlane;
      return true;
    }
    LeaveThroughPortal(ctx, p, hit->t, hit->triangle, out);
    return false;
  }
  const Material& m = room.materials[material];
  if (ctx.has_outside && m.kind == MaterialKind::kOutside) {
    // Out through a window: the path ends outside the building, stored nowhere.
    EndPath(&c.exited, p.bounce, &c);
    return false;
  }
  const Vec3f position = p.origin + p.dir * hit->t;
  // Orient the normal towards the side the photon arrived from.
  const Vec3f n = Dot(hit->normal, p.dir) < 0.0f ? hit->normal : -hit->normal;
  // Without mirrors in the room every surface is diffuse: the material's kind is not read.
  const bool mirror = ctx.has_mirrors && m.kind == MaterialKind::kMirror;
  if (!mirror) StoreImpact(p, position, n, out);
  if (p.bounce >= ctx.max_bounces) {
    EndPath(&c.capped, p.bounce + 1, &c);
    return false;
  }
  PathRandom rng(p.key, p.bounce);
  // Russian roulette on the largest reflectance: survivors are reweighted by albedo / q, so the
  // expected flux is unchanged and no channel's weight grows.
  const float q = MaxComponent(m.albedo);
  if (!(rng.Uniform() < q)) {
    EndPath(&c.absorbed, p.bounce + 1, &c);
    return false;
  }
  p.power = p.power * (m.albedo / q);
  // From the incoming ray, so before the new direction is drawn; only for a photon that goes on.
  p.origin = RestartPoint(p.origin, p.dir, hit->t, n, ctx.surface_offset);
  if (mirror) {
    p.dir = Normalize(p.dir - n * (2.0f * Dot(p.dir, n)));
    p.caustic = p.primary || p.caustic;
  } else {
    const float u1 = rng.Uniform(), u2 = rng.Uniform();
    p.dir = CosineHemisphere(n, u1, u2);
    p.caustic = false;
  }
  p.bounce++;
  p.primary = false;
  l.t_near = 0.0f;
  return true;
}

// Follows photons 0 .. count-1 (make(i, &photon) sets photon i up) until each path ends in this
// room or leaves it, kRayLanes photons at a time: every round casts one ray per photon in flight
// through IntersectLanes, and a lane whose path ended takes the next photon. A photon's path
// depends only on the photon (its random numbers are a function of its path id and bounce), not
// on the photons beside it; the order of the impacts in *out depends only on `count` and the
// paths.
template <typename MakePhoton>
void TraceLanes(const RoomContext& ctx, uint32_t count, const MakePhoton& make, ChunkResult* out) {
  Lane lanes[kRayLanes];
  RayLanes rays;
  std::optional<RayHit> hits[kRayLanes];
  uint32_t next = 0;
  int in_flight = 0;
  // Lane k takes the next photon, or is left out of the casts when none is left.
  auto refill = [&](int k) {
    if (next < count) {
      lanes[k] = Lane();
      make(next++, &lanes[k].p);
      rays.valid[k] = -1;
      ++in_flight;
    } else {
      rays.valid[k] = 0;
    }
  };
  for (int k = 0; k < kRayLanes; ++k) {
    rays.t_far[k] = INFINITY;
    refill(k);
  }
  while (in_flight > 0) {
    for (int k = 0; k < kRayLanes; ++k) {
      const Lane& l = lanes[k];
      rays.org_x[k] = l.p.origin.x;
      rays.org_y[k] = l.p.origin.y;
      rays.org_z[k] = l.p.origin.z;
      rays.dir_x[k] = l.p.dir.x;
      rays.dir_y[k] = l.p.dir.y;
      rays.dir_z[k] = l.p.dir.z;
      rays.t_near[k] = l.t_near;
    }
    ctx.accel->IntersectLanes(rays, hits);
    for (int k = 0; k < kRayLanes; ++k) {
      if (!rays.valid[k] || Advance(ctx, lanes[k], hits[k], out)) continue;
      --in_flight;
      refill(k);
    }
  }
}

}  // namespace

void EmitAndPropagate(const RoomContext& ctx, uint32_t light_index, uint32_t first, uint32_t count,
                      uint32_t photons_per_light, ChunkResult* out) {
  const Light& light = ctx.room->lights[light_index];
  const Vec3f power = light.power / float(photons_per_light);
  Vec3f normal{0, 0, 1};
  if (light.kind == LightKind::kRect) normal = Normalize(Cross(light.edge_u, light.edge_v));
  out->counters.emitted += count;
  TraceLanes(
      ctx, count,
      [&](uint32_t i, Photon* p) {
        p->path_id = MakePathId(light.id, first + i);
        p->key = PathKey(ctx.seed, p->path_id);
        PathRandom rng(p->key, PathRandom::kEmission);
        const float u1 = rng.Uniform(), u2 = rng.Uniform();
        if (light.kind == LightKind::kPoint) {
          p->origin = light.position;
          p->dir = UniformSphere(u1, u2);
        } else if (light.kind == LightKind::kGoniometric) {
          // Directions with density I / total (schema/intensity_table.h), each photon power / N:
          // the emitted power is the light's, its distribution the table's.
          p->origin = light.position;
          const Vec3f local = light.intensity->Sample(u1, u2, rng.Uniform());
          p->dir = Normalize(LuminaireToWorld(local, light.edge_u, light.edge_v));
        } else {
          const float u3 = rng.Uniform(), u4 = rng.Uniform();
          p->origin =
              light.position + light.edge_u * u1 + light.edge_v * u2 + normal * ctx.surface_offset;
          p->dir = CosineHemisphere(normal, u3, u4);
        }
        p->power = power;
        p->bounce = 0;
        p->primary = true;
        p->caustic = false;
      },
      out);
}

void PropagatePending(const RoomContext& ctx, const PendingPhoton* photons, size_t count,
                      ChunkResult* out) {
  const Vec3d origin = ctx.room->origin;
  out->counters.entered += count;
  TraceLanes(
      ctx, uint32_t(count),
      [&](uint32_t i, Photon* p) {
        const PendingPhoton& in = photons[i];
        p->dir = {in.direction[0], in.direction[1], in.direction[2]};
        p->origin = PortalEntryPoint(
            *ctx.room, in.from_room,
            Vec3d(in.position[0] - origin.x, in.position[1] - origin.y, in.position[2] - origin.z),
            p->dir, ctx.surface_offset);
        p->power = {in.power[0], in.power[1], in.power[2]};
        p->path_id = in.path_id;
        p->key = PathKey(ctx.seed, p->path_id);
        p->bounce = in.bounce;
        p->primary = (in.flags & kPendingPrimary) != 0;
        p->caustic = (in.flags & kPendingCaustic) != 0;
      },
      out);
}

}  // namespace cellar
