// Light-to-room visibility (what the renderer and `probe --direct rays` shade each room with,
// ReadRoomLights) against brute force: every light of a small building shoots many unreflected
// rays through every portal, and the direct flux each light lands in each room is counted. No
// light that gives a room more than 1% of its direct flux may be missing from the room's lights.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "accel/portal_entry.h"
#include "accel/room_accel_loader.h"
#include "base/math.h"
#include "base/mix.h"
#include "modeler/generate.h"
#include "render/room_lights.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/expect_verifies.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

std::unique_ptr<BuildingDb> MakeBuilding(const std::string& dir, const std::string& preset,
                                         uint32_t floors) {
  GenerateOptions g;
  g.preset = preset;
  g.floors = floors;
  g.threads = 1;
  return GeneratedBuilding(dir, g);
}

// Every room of the building in memory with its BVH: the brute force loads them all.
struct WholeBuilding {
  std::unique_ptr<RayDevice> device;
  std::vector<Room> rooms;
  std::vector<std::unique_ptr<RoomAccel>> accels;
};

Status LoadAll(BuildingDb& db, WholeBuilding* b) {
  CELLAR_RETURN_IF_ERROR(RayDevice::Create(&b->device));
  ReadTransaction rt;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
  const uint32_t n = db.meta().room_count;
  b->rooms.resize(n);
  b->accels.resize(n);
  for (uint32_t r = 0; r < n; ++r) {
    CELLAR_RETURN_IF_ERROR(ReadRoom(rt, db.tables(), r, &b->rooms[r]));
    CELLAR_RETURN_IF_ERROR(LoadRoomAccel(AccelKind::kEmbree, *b->device, rt, db.tables(),
                                         b->rooms[r], &b->accels[r]));
  }
  return Status::OK();
}

// The room where the unreflected ray from `p` (world, in room `room`) along `d` first meets a
// surface, through any number of portals; -1 when it escapes.
int FirstHitRoom(const WholeBuilding& b, uint32_t room, Vec3d p, Vec3f d) {
  uint32_t from = room;
  for (int crossing = 0; crossing < 1024; ++crossing) {
    const Room& r = b.rooms[room];
    const Vec3d local = p - r.origin;
    Vec3f o = local.ToFloat();
    float t_near = kSurfaceEpsilon;
    if (crossing > 0) {
      o = PortalEntryPoint(r, from, local, d, kSurfaceEpsilon);
      t_near = 0;
    }
    const std::optional<RayHit> hit =
        b.accels[room]->Intersect(o, d, t_near, std::numeric_limits<float>::infinity());
    if (!hit) return -1;
    if (r.triangle_material[hit->triangle] != kPortalMaterial) return int(room);
    const int portal = r.PortalOfTriangle(hit->triangle);
    if (portal < 0) return int(room);
    p = r.origin + Vec3d(o) + Vec3d(d * hit->t);
    from = room;
    room = r.portals[size_t(portal)].neighbour;
  }
  return -1;
}

struct Uniform {
  uint64_t state;
  double Next() {
    state += kSplitMix64Gamma;
    return double(SplitMix64Finalize(state) >> 11) * 0x1p-53;
  }
};

// flux[room][light id]: rays of each light (N per light, each carrying power/N, summed over RGB)
// whose first hit lies in each room, and the count of those rays.
struct DirectFlux {
  std::vector<std::map<uint32_t, uint64_t>> hits;  // per room: light id -> rays
  std::vector<double> ray_power;                   // per light id: its power / N
  std::vector<uint32_t> light_room;                // per light id
};

DirectFlux BruteForce(const WholeBuilding& b, uint32_t rays_per_light) {
  DirectFlux f;
  f.hits.resize(b.rooms.size());
  for (uint32_t r = 0; r < b.rooms.size(); ++r) {
    for (const Light& l : b.rooms[r].lights) {
      if (f.ray_power.size() <= l.id) f.ray_power.resize(l.id + 1), f.light_room.resize(l.id + 1);
      f.ray_power[l.id] = (double(l.power.x) + l.power.y + l.power.z) / rays_per_light;
      f.light_room[l.id] = r;
      Uniform u{SplitMix64Finalize(l.id + 12345)};
      const Vec3d corner = b.rooms[r].origin + Vec3d(l.position);
      Vec3f n = Normalize(Cross(l.edge_u, l.edge_v));
      // An orthonormal frame around a rect light's normal.
      const Vec3f a = std::fabs(n.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
      const Vec3f t1 = Normalize(Cross(n, a)), t2 = Cross(n, t1);
      for (uint32_t i = 0; i < rays_per_light; ++i) {
        Vec3d p = corner;
        Vec3f d;
        if (l.kind == LightKind::kRect) {
          const double fu = u.Next(), fv = u.Next();
          p = {p.x + l.edge_u.x * fu + l.edge_v.x * fv, p.y + l.edge_u.y * fu + l.edge_v.y * fv,
               p.z + l.edge_u.z * fu + l.edge_v.z * fv};
          // Cosine-weighted about the normal: a Lambertian panel's photons.
          const double r1 = u.Next(), phi = 2 * kPi * u.Next();
          const float s = float(std::sqrt(r1)), c = float(std::sqrt(1 - r1));
          d = t1 * (s * float(std::cos(phi))) + t2 * (s * float(std::sin(phi))) + n * c;
        } else {
          const double z = 1 - 2 * u.Next(), phi = 2 * kPi * u.Next();
          const double s = std::sqrt(std::max(0.0, 1 - z * z));
          d = Vec3f{float(s * std::cos(phi)), float(s * std::sin(phi)), float(z)};
        }
        const int room = FirstHitRoom(b, r, p, Normalize(d));
        if (room >= 0) f.hits[size_t(room)][l.id]++;
      }
    }
  }
  return f;
}

struct Missing {
  int lights_over_1_percent = 0;  // (light, room) pairs shown above 1% at 3 sigma
  int of_other_rooms = 0;         // of which the light is another room's
  int missing = 0;                // of which the room's lights leave out
  double lights_per_room = 0, max_lights = 0;
};

// The pairs whose flux is above 1% of their room's direct flux, shown at 3 standard deviations:
// a light's ray count in a room is binomial, so (count - 3 sqrt(count)) rays is below the true
// count with probability 0.9987; the room's total (thousands of rays) is taken as exact.
Missing CheckAgainst(BuildingDb& db, const DirectFlux& f) {
  Missing m;
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  for (uint32_t r = 0; r < f.hits.size(); ++r) {
    Room room;
    EXPECT_OK(ReadRoom(rt, db.tables(), r, &room));
    std::vector<RoomLight> lights;
    EXPECT_OK(ReadRoomLights(rt, db.tables(), r, room, &lights));
    m.lights_per_room += double(lights.size()) / f.hits.size();
    m.max_lights = std::max(m.max_lights, double(lights.size()));
    double total = 0;
    for (auto [id, n] : f.hits[r]) total += double(n) * f.ray_power[id];
    for (auto [id, n] : f.hits[r]) {
      const double low = (double(n) - 3 * std::sqrt(double(n))) * f.ray_power[id];
      if (!(low > 0.01 * total)) continue;
      ++m.lights_over_1_percent;
      if (f.light_room[id] != r) ++m.of_other_rooms;
      bool listed = false;
      for (const RoomLight& l : lights) listed |= l.light.id == id;
      if (!listed) {
        ++m.missing;
        std::printf("  room %u misses light %u of room %u: %.2f%% of its direct flux\n", r, id,
                    f.light_room[id], 100 * double(n) * f.ray_power[id] / total);
      }
    }
  }
  return m;
}

void Trace(BuildingDb& db, uint32_t photons, uint32_t light_samples, TraceSummary* sum) {
  TraceOptions o;
  o.photons_per_light = photons;
  o.light_samples_per_portal = light_samples;
  o.threads = 2;
  ASSERT_OK(TraceBuilding(db, o, sum));
}

class LightVisibility : public ::testing::TestWithParam<const char*> {};

// Rooms off corridors and corridors off halls: lights seen through two and three doors. Photons
// alone are few (300 per light), so that they miss lights the rays must find.
TEST_P(LightVisibility, NoLightAboveOnePercentOfARoomsDirectFluxIsMissing) {
  TempDir dir;
  auto db = MakeBuilding(dir.Sub("b"), GetParam(), 1);
  WholeBuilding b;
  ASSERT_OK(LoadAll(*db, &b));
  const DirectFlux flux = BruteForce(b, 20000);

  TraceSummary photons_only;
  Trace(*db, 300, 0, &photons_only);
  const Missing without = CheckAgainst(*db, flux);
  TraceSummary with_rays;
  {
    TraceOptions o;
    o.photons_per_light = 300;
    o.threads = 2;
    o.restart = true;
    ASSERT_OK(TraceBuilding(*db, o, &with_rays));
  }
  const Missing with = CheckAgainst(*db, flux);
  std::printf(
      "%s: %zu rooms; %d (light, room) pairs above 1%% of the room's direct flux, %d of them "
      "lights of another room; photons only: %d missing, %.1f lights per room (max %.0f); with "
      "rays: %d missing, %.1f lights per room (max %.0f), %llu rays, %llu room loads\n",
      GetParam(), b.rooms.size(), with.lights_over_1_percent, with.of_other_rooms,
      without.missing, without.lights_per_room, without.max_lights, with.missing,
      with.lights_per_room, with.max_lights, (unsigned long long)with_rays.light_rays,
      (unsigned long long)with_rays.light_ray_loads);
  EXPECT_GT(with.of_other_rooms, 0);
  EXPECT_EQ(with.missing, 0);
  EXPECT_GE(with.lights_per_room, without.lights_per_room);
}

INSTANTIATE_TEST_SUITE_P(Presets, LightVisibility, ::testing::Values("lshape", "octagon"));

TraceState StateOf(BuildingDb& db) {
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  TraceState state;
  EXPECT_OK(ReadTraceState(rt, db.tables(), db.meta().room_count, &state));
  return state;
}

// A trace whose light rays are not done is unfinished; `cellar trace` then runs them (from where
// the progress record says) and stores what a trace that ran them at once stores, on any number
// of threads.
TEST(LightVisibilityStages, ATraceWithLightRaysLeftIsUnfinishedAndResumes) {
  TempDir dir;
  auto fresh = MakeBuilding(dir.Sub("a"), "lshape", 1);
  TraceSummary sum;
  Trace(*fresh, 300, 16, &sum);
  EXPECT_TRUE(StateOf(*fresh).finished());
  EXPECT_GT(sum.light_ray_pairs_added, 0u);

  auto resumed = MakeBuilding(dir.Sub("b"), "lshape", 1);
  Trace(*resumed, 300, 0, &sum);
  EXPECT_TRUE(StateOf(*resumed).finished());  // no light rays asked for: photons only
  ASSERT_OK(resumed->env().Update([&](WriteTransaction& txn) {
    return WriteLightRayProgress(txn, resumed->tables(), LightRayProgress{16, 0});
  }));
  const TraceState left = StateOf(*resumed);
  EXPECT_FALSE(left.finished());
  EXPECT_EQ(left.light_ray_rooms, resumed->meta().room_count);
  EXPECT_NE(left.Remaining().find("light rays"), std::string::npos) << left.Remaining();
  Trace(*resumed, 300, 16, &sum);
  EXPECT_TRUE(StateOf(*resumed).finished());
  EXPECT_EQ(sum.emitted_paths, 0u);
  EXPECT_EQ(LightIdsByRoom(*resumed), LightIdsByRoom(*fresh));
  ExpectVerifies(*resumed);

  // The rays of one thread find what those of two find.
  auto one_thread = MakeBuilding(dir.Sub("c"), "lshape", 1);
  TraceOptions o;
  o.photons_per_light = 300;
  o.threads = 1;
  ASSERT_OK(TraceBuilding(*one_thread, o, &sum));
  EXPECT_EQ(LightIdsByRoom(*one_thread), LightIdsByRoom(*fresh));
}

// An enfilade: kRooms rooms in a row along x, each joined to the next by a door (y in [1.5, 2.5],
// z in [0, 2.1]) in line with the others, one 100 W point light in room 0 in line with the doors.
// Every other room is lit by it alone, through 1 to kRooms - 1 doors: the last sees it through a
// window of about 0.05% of its photons, which 300 photons per light do not cross.
TEST(LightVisibilityEnfilade, RoomsSeveralDoorsAwayListTheLight) {
  constexpr uint32_t kRooms = 6;
  const Vec3f grey{0.5f, 0.5f, 0.5f};
  std::vector<Room> rooms;
  for (uint32_t id = 0; id < kRooms; ++id) {
    test_building::RoomBuilder b(id, {4.0 * id, 0, 0});
    const uint16_t m = b.AddMaterial(grey);
    b.AxisQuad(2, 0, 0, 4, 0, 4, m);
    b.AxisQuad(2, 3, 0, 4, 0, 4, m);
    b.AxisQuad(1, 0, 0, 3, 0, 4, m);
    b.AxisQuad(1, 4, 0, 3, 0, 4, m);
    if (id == 0) {
      b.AxisQuad(0, 0, 0, 4, 0, 3, m);
    } else {
      test_building::WallWithDoor(&b, 0, m);
    }
    if (id + 1 == kRooms) {
      b.AxisQuad(0, 4, 0, 4, 0, 3, m);
    } else {
      test_building::WallWithDoor(&b, 4, m);
    }
    using test_building::kDoorY0, test_building::kDoorY1, test_building::kDoorZ1;
    if (id > 0) b.Portal(0, 0, kDoorY0, kDoorY1, 0, kDoorZ1, id - 1);
    if (id + 1 < kRooms) b.Portal(0, 4, kDoorY0, kDoorY1, 0, kDoorZ1, id + 1);
    if (id == 0) b.PointLight(0, {1, 2, 1.2f}, {100, 100, 100});
    rooms.push_back(b.room());
  }
  TempDir dir;
  auto db = test_building::WriteBuilding(dir.Sub("b"), rooms);
  WholeBuilding b;
  ASSERT_OK(LoadAll(*db, &b));
  const DirectFlux flux = BruteForce(b, 400000);
  for (uint32_t r = 0; r < kRooms; ++r) {
    std::printf("room %u: %llu rays of the light\n", r,
                (unsigned long long)(flux.hits[r].count(0) ? flux.hits[r].at(0) : 0));
  }

  TraceSummary sum;
  Trace(*db, 300, 0, &sum);
  const Missing without = CheckAgainst(*db, flux);
  TraceOptions o;
  o.photons_per_light = 300;
  o.threads = 2;
  o.restart = true;
  ASSERT_OK(TraceBuilding(*db, o, &sum));
  const Missing with = CheckAgainst(*db, flux);
  std::printf("enfilade of %u rooms: %d rooms lit above 1%% by the light; photons only miss %d, "
              "with rays %d (%llu rays)\n",
              kRooms, with.lights_over_1_percent, without.missing, with.missing,
              (unsigned long long)sum.light_rays);
  EXPECT_EQ(with.lights_over_1_percent, int(kRooms));  // every room, shown by the brute force
  EXPECT_GT(without.missing, 0);                       // photons alone miss the far rooms
  EXPECT_EQ(with.missing, 0);
  ExpectVerifies(*db);
}

}  // namespace
}  // namespace cellar
