// Photons at the edges of generated rooms, where float rounding decides which side of a surface a
// point lies on: crossing a portal on (or within rounding of) its boundary, where the doorway
// meets the wall around it and the floor under it, and reflecting in the corners of the shell.
// The rooms are the tower's (modeler/preset_tower.cc), built one at a time as `cellar generate`
// builds them: a corridor 157 m long, where a float's spacing is 1.5e-5 m, offices, the library and
// the stair rooms joined by a stairwell. A room is closed (its portals are triangles too), so a
// photon inside it always hits something: every escaped path is a photon that was let out.
#include "tracer/propagate.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "accel/room_accel.h"
#include "base/split_mix64.h"
#include "modeler/generate.h"

namespace cellar {
namespace {

// Rooms of the tower's first two floors by floor and name, each built once.
class TowerRooms {
 public:
  TowerRooms() {
    GenerateOptions o;
    o.preset = "tower";
    o.floors = 2;
    o.seed = 1;
    EXPECT_TRUE(PresetRooms::Plan(o, &plan_).ok());
    EXPECT_TRUE(RayDevice::Create(&device_).ok());
  }

  uint32_t Id(uint32_t floor, const std::string& name) const {
    uint32_t id = 0;
    Status s = plan_->Find(floor, name, &id);
    EXPECT_TRUE(s.ok()) << s.ToString();
    return id;
  }

  struct Loaded {
    Room room;
    std::unique_ptr<RoomAccel> accel;
  };
  Loaded& Get(uint32_t id) {
    std::unique_ptr<Loaded>& l = loaded_[id];
    if (!l) {
      l = std::make_unique<Loaded>();
      EXPECT_TRUE(plan_->Build(id, &l->room).ok());
      EXPECT_TRUE(EmbreeRoomAccel::Build(*device_, l->room, &l->accel).ok());
    }
    return *l;
  }

  static RoomContext Context(Loaded& l) {
    RoomContext ctx;
    ctx.room = &l.room;
    ctx.accel = l.accel.get();
    ctx.max_bounces = 8;
    return ctx;
  }

 private:
  std::unique_ptr<PresetRooms> plan_;
  std::unique_ptr<RayDevice> device_;
  std::map<uint32_t, std::unique_ptr<Loaded>> loaded_;
};

Vec3d WorldVertex(const Room& r, uint32_t v) {
  const Vec3f p = r.vertices[v];
  return r.origin + Vec3d(p.x, p.y, p.z);
}

Vec3d Scale(Vec3d v, double s) { return {v.x * s, v.y * s, v.z * s}; }
Vec3d Lerp(Vec3d a, Vec3d b, double s) { return a + Scale(b - a, s); }
Vec3d Unit(Vec3d v) { return Scale(v, 1.0 / std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z)); }
double DotD(Vec3d a, Vec3d b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3d CrossD(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// A unit direction uniform over the half space Dot(d, n) > 0.
Vec3f Into(Vec3d n, SplitMix64& rng) {
  for (;;) {
    const double z = rng.Uniform(-1, 1), phi = rng.Uniform(0, 2 * M_PI);
    const double s = std::sqrt(1 - z * z);
    Vec3d d{s * std::cos(phi), s * std::sin(phi), z};
    const double c = DotD(d, n);
    if (std::abs(c) < 1e-3) continue;
    if (c < 0) d = Scale(d, -1.0);
    return Vec3f(float(d.x), float(d.y), float(d.z));
  }
}

uint64_t Escaped(const ChunkResult& r) { return r.counters.escaped; }

// Photons handed from room `from` to room `to` through each portal between them, on its boundary
// edges and within float rounding of them (1e-6 and 1e-5 m either way along the portal's plane and
// 1e-6 m either way across it: the spread of a hit point o + d t computed in float, 157 m from its
// room's origin), heading into `to` in every direction. None may escape `to`.
uint64_t EscapesThroughPortals(TowerRooms& rooms, uint32_t from, uint32_t to, uint64_t* sent) {
  const Room& r = rooms.Get(from).room;
  TowerRooms::Loaded& dest = rooms.Get(to);
  Vec3d lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (uint32_t v = 0; v < dest.room.vertices.size(); ++v) {
    lo = Min(lo, WorldVertex(dest.room, v));
    hi = Max(hi, WorldVertex(dest.room, v));
  }
  const Vec3d centre = Lerp(lo, hi, 0.5);
  SplitMix64 rng(from * 1000003ull + to);
  std::vector<PendingPhoton> photons;
  int portals = 0;
  for (const Portal& p : r.portals) {
    if (p.neighbour != to) continue;
    ++portals;
    // The portal's boundary: the edges of its triangles that no other of its triangles shares.
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = r.triangles[t].v[k], b = r.triangles[t].v[(k + 1) % 3];
        edges[{std::min(a, b), std::max(a, b)}]++;
      }
    }
    const Triangle& t0 = r.triangles[p.first_triangle];
    const Vec3d p0 = WorldVertex(r, t0.v[0]);
    Vec3d n = Unit(CrossD(WorldVertex(r, t0.v[1]) - p0, WorldVertex(r, t0.v[2]) - p0));
    if (DotD(centre - p0, n) < 0) n = Scale(n, -1.0);  // towards the room entered
    for (const auto& [edge, count] : edges) {
      if (count != 1) continue;
      const Vec3d a = WorldVertex(r, edge.first), b = WorldVertex(r, edge.second);
      const Vec3d across = Unit(CrossD(n, b - a));  // in the plane, perpendicular to the edge
      for (int i = 0; i < 400; ++i) {
        // The ends of the edge (the portal's corners) and points along it.
        const double s = i < 2 ? double(i) : rng.Uniform();
        static constexpr double kAlong[] = {0, 1e-6, -1e-6, 1e-5, -1e-5};
        static constexpr double kAcross[] = {0, 1e-6, -1e-6};
        const Vec3d at =
            Lerp(a, b, s) + Scale(across, kAlong[i % 5]) + Scale(n, kAcross[(i / 5) % 3]);
        const Vec3f d = Into(n, rng);
        PendingPhoton ph{};
        ph.position[0] = at.x;
        ph.position[1] = at.y;
        ph.position[2] = at.z;
        ph.direction[0] = d.x;
        ph.direction[1] = d.y;
        ph.direction[2] = d.z;
        ph.power[0] = ph.power[1] = ph.power[2] = 1;
        ph.path_id = MakePathId(from, uint32_t(photons.size()));
        ph.flags = kPendingPrimary;
        ph.from_room = from;
        photons.push_back(ph);
      }
    }
  }
  EXPECT_GT(portals, 0) << "no portal from " << r.name << " to " << dest.room.name;
  ChunkResult out;
  PropagatePending(TowerRooms::Context(dest), photons.data(), photons.size(), &out);
  *sent += photons.size();
  EXPECT_EQ(out.counters.entered, photons.size());
  return Escaped(out);
}

TEST(Propagate, PhotonsCrossingAtAPortalsEdgeStayInTheRoom) {
  TowerRooms rooms;
  const uint32_t corridor = rooms.Id(0, "corridor A"), spine = rooms.Id(0, "spine AB");
  const uint32_t stairs = rooms.Id(0, "stairs south"), stairs_up = rooms.Id(1, "stairs south");
  const uint32_t library = rooms.Id(0, "library"), corridor_b = rooms.Id(0, "corridor B");
  // Doors along the corridor (its west end, its east end, far from its origin), the spine's, the
  // stair room's and the library's, and the stairwell between two floors; both ways.
  const std::vector<std::pair<uint32_t, uint32_t>> pairs = {{corridor, rooms.Id(0, "room 0- 1")},
                                                            {corridor, rooms.Id(0, "room 0- 23")},
                                                            {corridor, rooms.Id(0, "room 1-W1")},
                                                            {corridor, rooms.Id(0, "room 1-E1")},
                                                            {corridor, rooms.Id(0, "room 1-E10")},
                                                            {corridor, spine},
                                                            {stairs, spine},
                                                            {library, corridor_b},
                                                            {stairs, stairs_up}};
  uint64_t sent = 0;
  for (const auto& [a, b] : pairs) {
    for (const auto& [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
      EXPECT_EQ(EscapesThroughPortals(rooms, from, to, &sent), 0u)
          << "photons from " << rooms.Get(from).room.name << " escaped " << rooms.Get(to).room.name;
    }
  }
  EXPECT_EQ(sent, pairs.size() * 2 * 4 * 400);  // one portal of four edges per pair and way
}

// Point lights 0.1 mm inside each corner of the shell: their photons hit the faces within a
// fraction of a millimetre of the edges where they meet, where the hit point o + d t, rounded to
// float, falls a few ulps beyond the other face about as often as not. The next ray must start
// inside the room all the same. The corners are 3 to 157 m from the room's origin.
TEST(Propagate, PhotonsReflectedInTheShellsCornersStayInTheRoom) {
  TowerRooms rooms;
  constexpr uint32_t kPhotons = 20000;
  for (const auto& [floor, name] :
       std::vector<std::pair<uint32_t, std::string>>{{0, "corridor A"},
                                                     {1, "room 4-E3"},
                                                     {0, "room 7- 1"},
                                                     {0, "library"},
                                                     {1, "stairs south"}}) {
    TowerRooms::Loaded& l = rooms.Get(rooms.Id(floor, name));
    Room& room = l.room;
    Vec3f lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (const Vec3f& v : room.vertices) {
      lo = Min(lo, v);
      hi = Max(hi, v);
    }
    room.lights.clear();
    for (int c = 0; c < 8; ++c) {
      Light light;
      light.id = uint32_t(c);
      light.kind = LightKind::kPoint;
      light.position = {(c & 1) ? hi.x - 1e-4f : lo.x + 1e-4f,
                        (c & 2) ? hi.y - 1e-4f : lo.y + 1e-4f,
                        (c & 4) ? hi.z - 1e-4f : lo.z + 1e-4f};
      light.power = {1, 1, 1};
      room.lights.push_back(light);
    }
    const RoomContext ctx = TowerRooms::Context(l);
    for (uint32_t c = 0; c < 8; ++c) {
      ChunkResult out;
      EmitAndPropagate(ctx, c, 0, kPhotons, kPhotons, &out);
      EXPECT_EQ(out.counters.emitted, kPhotons);
      EXPECT_EQ(Escaped(out), 0u) << "F" << floor << " " << name << ", corner " << c << ": "
                                  << Escaped(out) << " of " << kPhotons << " photons escaped";
    }
  }
}

}  // namespace
}  // namespace cellar
