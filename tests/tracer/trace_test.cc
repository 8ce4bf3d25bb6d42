// Tracer tests on real generated buildings: energy against the analytic answer, the path ledger,
// portal transparency, and independence from the thread count.
#include "tracer/trace.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "accel/room_accel_loader.h"
#include "modeler/generate.h"
#include "schema/digest.h"
#include "schema/keys.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tests/support/watchdog.h"

namespace cellar {
namespace {

RoomStats TotalStats(BuildingDb& db, std::vector<RoomStats>* per_room = nullptr) {
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  RoomStats total;
  for (uint32_t r = 0; r < db.meta().room_count; ++r) {
    RoomStats s;
    EXPECT_OK(ReadRoomStats(rt, db.tables(), r, &s));
    total.Add(s);
    if (per_room) per_room->push_back(s);
  }
  return total;
}

// Every impact of the building, in world coordinates, with the room it is stored in.
struct WorldImpact {
  uint32_t room;
  Vec3d position;
  Vec3f power;
  Vec3f normal;
  PhotonImpact raw;
};

std::vector<WorldImpact> AllImpacts(BuildingDb& db) {
  std::vector<WorldImpact> out;
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  for (uint32_t r = 0; r < db.meta().room_count; ++r) {
    Room room;
    EXPECT_OK(ReadRoom(rt, db.tables(), r, &room));
    Status s = ForEachImpactBlock(
        rt, db.tables(), r, [&](uint64_t, ByteView value, const std::string& where) {
          ImpactBlockScratch scratch;
          MappedArray<PhotonImpact> block;
          CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(value, where, &scratch, &block));
          for (const PhotonImpact& p : block) {
            Vec3d w = room.origin + Vec3d(Vec3f(p.position[0], p.position[1], p.position[2]));
            out.push_back(WorldImpact{r, w, DecodeRgbe(p.power), DecodeOctahedral(p.normal), p});
          }
          return Status::OK();
        });
    EXPECT_OK(s);
  }
  return out;
}

// Every impact as (room, its stored bytes), sorted: equal for equal results, whatever the order
// the visits stored them in.
std::vector<std::string> CanonicalImpacts(BuildingDb& db) {
  std::vector<std::string> out;
  for (const WorldImpact& w : AllImpacts(db)) {
    out.push_back(std::to_string(w.room) + ":" +
                  std::string(reinterpret_cast<const char*>(&w.raw), sizeof(w.raw)));
  }
  std::sort(out.begin(), out.end());
  return out;
}

uint64_t PendingRecords(BuildingDb& db) {
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  uint64_t n = 0;
  EXPECT_OK(rt.Count(db.tables().pending, &n));
  return n;
}

// In a closed room whose every surface has albedo rho, each photon is stored at every diffuse hit
// and survives Russian roulette with probability rho without reweighting, so the number of impacts
// K of a path is geometric: P(K = k) = (1 - rho) rho^(k-1), E[K] = 1/(1 - rho), and
// Var[K] = rho / (1 - rho)^2. The stored power is Phi/N * sum K_i, with expectation Phi/(1 - rho)
// and standard deviation Phi/N * sqrt(N Var[K]). We allow 5 standard deviations.
TEST(Tracer, BoxStoresPhiOverOneMinusRho) {
  TempDir tmp;
  auto db = GeneratedBuilding(tmp.Sub("box"), "box");
  TraceOptions o;
  o.photons_per_light = 200000;
  o.max_bounces = 200;  // truncation bias rho^200: nil
  TraceSummary sum;
  Status s = TraceBuilding(*db, o, &sum);
  ASSERT_OK(s);

  ReadTransaction rt;
  ASSERT_OK(db->env().BeginRead(&rt));
  Room room;
  ASSERT_OK(ReadRoom(rt, db->tables(), 0, &room));
  rt.Close();
  ASSERT_EQ(room.lights.size(), 1u);
  const double rho = 0.5;
  for (const Material& m : room.materials) ASSERT_FLOAT_EQ(m.albedo.x, float(rho));
  const double phi = room.lights[0].power.x;
  const double n = o.photons_per_light;
  const double expected = phi / (1 - rho);
  const double sd = phi / n * std::sqrt(n * rho / ((1 - rho) * (1 - rho)));

  RoomStats total = TotalStats(*db);
  EXPECT_NEAR(total.stored_power[0], expected, 5 * sd);
  EXPECT_EQ(total.emitted_paths, uint64_t(n));
  EXPECT_EQ(total.escaped_paths, 0u) << "photons leaked out of a closed box";
  EXPECT_EQ(total.emitted_paths, total.absorbed_paths + total.escaped_paths + total.capped_paths);
  // The mean number of impacts per path is 1/(1 - rho) = 2, with standard deviation of the mean
  // sqrt(Var[K] / N).
  EXPECT_NEAR(double(total.impacts) / n, 1 / (1 - rho),
              5 * std::sqrt(rho / ((1 - rho) * (1 - rho)) / n));

  // The impacts as stored (RGBE, rounded to nearest: relative error at most 2^-8 per photon) sum to
  // the exact power within that bound.
  std::vector<WorldImpact> impacts = AllImpacts(*db);
  ASSERT_EQ(impacts.size(), total.impacts);
  double stored = 0;
  for (const WorldImpact& w : impacts) stored += w.power.x;
  EXPECT_NEAR(stored, total.stored_power[0], total.stored_power[0] * std::ldexp(1.0, -8));
}

// The fraction of direct (unreflected) impacts that land on the floor equals the solid angle of
// the floor seen from the light over 4 pi. For a rectangle of half-sides a, b centred below a
// point at height d: Omega = 4 atan(a b / (d sqrt(d^2 + a^2 + b^2))). The count is binomial.
TEST(Tracer, BoxDirectImpactsFollowSolidAngle) {
  TempDir tmp;
  auto db = GeneratedBuilding(tmp.Sub("box"), "box");
  TraceOptions o;
  o.photons_per_light = 100000;
  TraceSummary sum;
  ASSERT_OK(TraceBuilding(*db, o, &sum));
  ReadTransaction rt;
  ASSERT_OK(db->env().BeginRead(&rt));
  Room room;
  ASSERT_OK(ReadRoom(rt, db->tables(), 0, &room));
  rt.Close();
  Bounds3f b;
  for (Vec3f v : room.vertices) b.Extend(v);
  const Vec3f light = room.lights[0].position;
  const double a = (b.hi.x - b.lo.x) / 2, c = (b.hi.y - b.lo.y) / 2, d = light.z - b.lo.z;
  ASSERT_NEAR(light.x, (b.lo.x + b.hi.x) / 2, 1e-4);
  ASSERT_NEAR(light.y, (b.lo.y + b.hi.y) / 2, 1e-4);
  const double omega = 4 * std::atan(a * c / (d * std::sqrt(d * d + a * a + c * c)));
  const double p = omega / (4 * M_PI);
  uint64_t direct = 0, on_floor = 0;
  for (const WorldImpact& w : AllImpacts(*db)) {
    if (w.raw.bounce != 0) continue;
    ++direct;
    on_floor += w.position.z - (room.origin.z + b.lo.z) < 1e-4;
  }
  ASSERT_EQ(direct, o.photons_per_light);  // every photon hits something first
  const double sd = std::sqrt(direct * p * (1 - p));
  EXPECT_NEAR(double(on_floor), direct * p, 5 * sd);
}

// Two rooms joined by an open door against the same geometry as one room: the portal must be
// transparent. Photon paths use the same random numbers in both buildings (they depend on the
// path and the reflection count only, and crossing a portal is not a reflection), but each patch
// is compared with a tolerance as if the two estimates were independent: 5 standard deviations of
// the difference, each patch's variance estimated as the sum of its photons' squared powers (a
// compound Poisson sum).
TEST(Tracer, PortalIsTransparent) {
  TempDir tmp;
  auto split = GeneratedBuilding(tmp.Sub("split"), "two-rooms");
  auto merged = GeneratedBuilding(tmp.Sub("merged"), "two-rooms-merged");
  ASSERT_EQ(split->meta().room_count, 2u);
  ASSERT_EQ(merged->meta().room_count, 1u);
  TraceOptions o;
  o.photons_per_light = 100000;
  TraceSummary sum;
  ASSERT_OK(TraceBuilding(*split, o, &sum));
  ASSERT_GT(sum.portal_crossings, 0u);
  ASSERT_OK(TraceBuilding(*merged, o, &sum));

  // Patches: 0.5 m cells of the surfaces, keyed by the cell of the position and the normal.
  struct Patch {
    double power = 0, power2 = 0;
    uint64_t photons = 0;
  };
  auto bin = [](const std::vector<WorldImpact>& impacts) {
    std::map<std::array<int, 6>, Patch> patches;
    for (const WorldImpact& w : impacts) {
      std::array<int, 6> key = {
          int(std::floor(w.position.x / 0.5)), int(std::floor(w.position.y / 0.5)),
          int(std::floor(w.position.z / 0.5)), int(std::lround(w.normal.x * 2)),
          int(std::lround(w.normal.y * 2)),    int(std::lround(w.normal.z * 2))};
      Patch& p = patches[key];
      p.power += w.power.x;
      p.power2 += double(w.power.x) * w.power.x;
      p.photons++;
    }
    return patches;
  };
  auto a = bin(AllImpacts(*split));
  auto b = bin(AllImpacts(*merged));
  int compared = 0, lit_beyond_door = 0;
  for (const auto& [key, pa] : a) {
    auto it = b.find(key);
    const Patch pb = it == b.end() ? Patch() : it->second;
    if (pa.photons + pb.photons < 50) continue;
    const double sd = std::sqrt(pa.power2 + pb.power2);
    EXPECT_NEAR(pa.power, pb.power, 5 * sd)
        << "patch at cell " << key[0] << "," << key[1] << "," << key[2];
    ++compared;
    lit_beyond_door += key[0] >= 8 + 1;  // x >= 4.5 m: inside the second room
  }
  EXPECT_GT(compared, 100);
  EXPECT_GT(lit_beyond_door, 10);

  // The ledger is exact, and what leaves one room for the other enters it.
  std::vector<RoomStats> rooms;
  RoomStats total = TotalStats(*split, &rooms);
  EXPECT_EQ(total.emitted_paths, total.absorbed_paths + total.escaped_paths + total.capped_paths);
  EXPECT_EQ(total.escaped_paths, 0u);
  EXPECT_EQ(PendingRecords(*split), 0u);
  ASSERT_EQ(rooms.size(), 2u);
  for (uint32_t r = 0; r < 2; ++r) {
    for (const NeighbourFlow& f : rooms[r].neighbours) {
      uint64_t back_in = 0;
      for (const NeighbourFlow& g : rooms[f.room].neighbours) {
        if (g.room == r) back_in = g.photons_in;
      }
      EXPECT_EQ(f.photons_out, back_in) << "room " << r << " -> " << f.room;
    }
  }
  EXPECT_GT(rooms[0].photons_out, 0u);
  EXPECT_GT(rooms[1].photons_out, 0u);  // light comes back through the door too
  EXPECT_EQ(total.photons_in, total.photons_out);
}

// The impacts stored do not depend on the number of threads, nor on how the work is split into
// visits (small visits force many transactions and several loads per room).
TEST(Tracer, ResultDoesNotDependOnThreadsOrVisitSize) {
  TempDir tmp;
  auto one = GeneratedBuilding(tmp.Sub("one"), "two-rooms");
  auto two = GeneratedBuilding(tmp.Sub("two"), "two-rooms");
  TraceOptions o;
  o.photons_per_light = 20000;
  o.threads = 1;
  TraceSummary s1, s2;
  ASSERT_OK(TraceBuilding(*one, o, &s1));
  o.threads = 2;
  o.max_photons_per_visit = 3000;
  o.pending_block_photons = 100;
  o.portal_rows = 1;
  ASSERT_OK(TraceBuilding(*two, o, &s2));
  EXPECT_GT(s2.room_visits, s1.room_visits);
  EXPECT_EQ(CanonicalImpacts(*one), CanonicalImpacts(*two));
  RoomStats t = TotalStats(*two);
  EXPECT_EQ(t.emitted_paths, t.absorbed_paths + t.escaped_paths + t.capped_paths);
  EXPECT_EQ(PendingRecords(*two), 0u);
}

// The tail of a trace is many visits of a few photons each; they share transactions (one commit
// per group) and store exactly what one transaction per visit stores: the impacts equal those
// of a run whose visits are all large, and every visit is counted in the rooms' statistics.
TEST(Tracer, SmallVisitsShareTransactionsAndStoreTheSame) {
  TempDir tmp;
  auto grouped = GeneratedBuilding(tmp.Sub("grouped"), "lshape");
  auto reference = GeneratedBuilding(tmp.Sub("reference"), "lshape");
  TraceOptions o;
  o.photons_per_light = 2000;
  o.threads = 2;
  TraceSummary sr;
  ASSERT_OK(TraceBuilding(*reference, o, &sr));
  o.max_photons_per_visit = 1500;  // every visit is small: all of them go in groups
  TraceSummary sg;
  ASSERT_OK(TraceBuilding(*grouped, o, &sg));
  EXPECT_GT(sg.room_visits, sr.room_visits);
  EXPECT_LT(sg.commits, sg.room_visits / 4);
  EXPECT_EQ(CanonicalImpacts(*reference), CanonicalImpacts(*grouped));
  RoomStats t = TotalStats(*grouped);
  EXPECT_EQ(t.loads, sg.room_visits);
  EXPECT_EQ(t.emitted_paths, t.absorbed_paths + t.escaped_paths + t.capped_paths);
  EXPECT_EQ(PendingRecords(*grouped), 0u);
}

// After a finished trace: every path emitted ended (absorbed, escaped or capped), none escaped.
void ExpectEveryPathEndedInside(BuildingDb& db) {
  RoomStats t = TotalStats(db);
  EXPECT_EQ(t.emitted_paths, t.absorbed_paths + t.escaped_paths + t.capped_paths);
  EXPECT_EQ(t.escaped_paths, 0u);
}

// L-Shape with its uniform grids stored, as `cellar generate` leaves it.
std::unique_ptr<BuildingDb> LShapeWithGrids(const std::string& dir) {
  auto db = GeneratedBuilding(dir, "lshape");
  EXPECT_OK(BuildGrids(*db, nullptr));
  return db;
}

// With --accel embree, visits too small to pay for a BVH read the room's stored grid: on L-Shape
// at 2,000 photons per light most of the tail does. The choice depends only on durable state, so
// the result is the same on one thread and on two. A grid that cannot be read gives way to what
// the visit would have used without it: every grid damaged stores exactly what no grid stores.
TEST(Tracer, TinyVisitsReadTheStoredGridAndADamagedGridGivesWay) {
  TempDir tmp;
  auto with_grids = [&](const std::string& name) { return LShapeWithGrids(tmp.Sub(name)); };
  auto one = with_grids("one"), two = with_grids("two"), damaged = with_grids("damaged");
  auto none = GeneratedBuilding(tmp.Sub("none"), "lshape");
  // Every grid record of `damaged` keeps its length and loses its checksum.
  ASSERT_OK(damaged->env().Update([&](WriteTransaction& txn) -> Status {
    for (uint32_t r = 0; r < damaged->meta().room_count; ++r) {
      MappedBytes v;
      CELLAR_RETURN_IF_ERROR(txn.Get(damaged->tables().grids, RoomKey(r), &v));
      std::string bytes(reinterpret_cast<const char*>(v.bytes().data()), v.size());
      bytes[bytes.size() / 2] ^= 0x5a;
      CELLAR_RETURN_IF_ERROR(txn.Put(damaged->tables().grids, RoomKey(r), bytes));
    }
    return Status::OK();
  }));
  TraceOptions o;
  o.photons_per_light = 2000;
  TraceSummary s1, s2, sd, sn;
  o.threads = 1;
  ASSERT_OK(TraceBuilding(*one, o, &s1));
  o.threads = 2;
  ASSERT_OK(TraceBuilding(*two, o, &s2));
  ASSERT_OK(TraceBuilding(*damaged, o, &sd));
  ASSERT_OK(TraceBuilding(*none, o, &sn));
  EXPECT_GT(s1.grid_loads, s1.room_visits / 4) << s1.room_visits << " visits";
  EXPECT_EQ(s2.grid_loads, s1.grid_loads);
  EXPECT_EQ(CanonicalImpacts(*one), CanonicalImpacts(*two));
  EXPECT_EQ(sd.grid_loads, 0u);
  EXPECT_EQ(sn.grid_loads, 0u);
  EXPECT_EQ(CanonicalImpacts(*damaged), CanonicalImpacts(*none));
  ExpectEveryPathEndedInside(*one);
  ExpectEveryPathEndedInside(*damaged);
}

// Small visits of rooms that share no portal are traced together (a task per room). Such visits
// cannot feed one another, so with every visit's structure fixed (`--accel grid`: the schedule
// then decides nothing about the rays) the photons stored must be exactly those of the same
// building traced one visit at a time, which a database without facts records is (it does not
// know which rooms are neighbours). The same on 1 and 2 threads.
TEST(Tracer, BatchedSmallVisitsStoreWhatVisitsOneAtATimeStore) {
  TempDir tmp;
  auto one = LShapeWithGrids(tmp.Sub("one")), two = LShapeWithGrids(tmp.Sub("two"));
  auto alone = LShapeWithGrids(tmp.Sub("alone"));
  ASSERT_OK(alone->env().Update([&](WriteTransaction& txn) -> Status {
    for (uint32_t r = 0; r < alone->meta().room_count; ++r) {
      CELLAR_RETURN_IF_ERROR(txn.Delete(alone->tables().rooms, RoomFactsKey(r)));
    }
    return Status::OK();
  }));
  TraceOptions o;
  o.photons_per_light = 2000;
  o.accel = AccelKind::kGrid;
  TraceSummary s1, s2, sa;
  o.threads = 1;
  ASSERT_OK(TraceBuilding(*one, o, &s1));
  o.threads = 2;
  ASSERT_OK(TraceBuilding(*two, o, &s2));
  ASSERT_OK(TraceBuilding(*alone, o, &sa));
  EXPECT_GT(s1.batches, 0u);
  EXPECT_GT(s1.batched_visits, s1.batches);  // two or more visits each
  EXPECT_EQ(s2.batched_visits, s1.batched_visits);
  EXPECT_EQ(sa.batches, 0u);
  const auto impacts = CanonicalImpacts(*one);
  EXPECT_EQ(CanonicalImpacts(*two), impacts);
  EXPECT_EQ(CanonicalImpacts(*alone), impacts);
  ExpectEveryPathEndedInside(*one);
  ExpectEveryPathEndedInside(*alone);
}

// A point light over a large black floor: only direct light is stored (albedo 0 everywhere), and
// the photons reaching the annulus r1 <= r < r2 of the floor below a light at height h are the
// fraction Omega / (4 pi) of those emitted, Omega = 2 pi (h / sqrt(h^2 + r1^2) - h / sqrt(h^2 +
// r2^2)): the irradiance I cos(theta) / r^2 integrated over the annulus. Each count is binomial;
// we allow 5 standard deviations.
TEST(Tracer, PointLightOverAFloorFollowsInverseSquareCosine) {
  TempDir tmp;
  const float half = 50.0f, height = 10.0f, light_z = 2.0f;
  Room room;
  room.id = 0;
  room.name = "hall";
  room.origin = {-double(half), -double(half), 0.0};
  const float s = 2 * half;
  room.vertices = {{0, 0, 0},      {s, 0, 0},      {s, s, 0},      {0, s, 0},
                   {0, 0, height}, {s, 0, height}, {s, s, height}, {0, s, height}};
  // Inward-facing faces of the box (winding is irrelevant to the tracer, which orients normals
  // towards the incoming photon).
  const uint32_t faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (const auto& f : faces) {
    room.triangles.push_back({{f[0], f[1], f[2]}});
    room.triangles.push_back({{f[0], f[2], f[3]}});
  }
  Material black;
  black.albedo = {0, 0, 0};
  black.name = "black";
  room.materials = {black};
  room.triangle_material.assign(room.triangles.size(), 0);
  Light light;
  light.id = 0;
  light.kind = LightKind::kPoint;
  light.position = {half, half, light_z};
  light.power = {100, 100, 100};
  room.lights = {light};
  std::unique_ptr<BuildingDb> db = test_building::WriteBuilding(tmp.Sub("floor"), {room});
  ASSERT_NE(db, nullptr);
  TraceOptions o;
  o.photons_per_light = 400000;
  TraceSummary sum;
  Status st = TraceBuilding(*db, o, &sum);
  ASSERT_OK(st);

  const double h = light_z, n = o.photons_per_light;
  const double edges[] = {0, 0.5, 1, 2, 3, 5, 8, 12, 20, 35};
  constexpr int kBins = std::size(edges) - 1;
  uint64_t counts[kBins] = {};
  uint64_t total = 0;
  for (const WorldImpact& w : AllImpacts(*db)) {
    ++total;
    EXPECT_EQ(w.raw.bounce, 0) << "albedo 0 reflects nothing";
    if (std::abs(w.position.z) > 1e-4) continue;
    const double r = std::hypot(w.position.x, w.position.y);
    for (int b = 0; b < kBins; ++b) {
      if (r >= edges[b] && r < edges[b + 1]) counts[b]++;
    }
  }
  EXPECT_EQ(total, uint64_t(n));  // every photon hits one black surface and is absorbed
  for (int b = 0; b < kBins; ++b) {
    const double omega = 2 * M_PI *
                         (h / std::sqrt(h * h + edges[b] * edges[b]) -
                          h / std::sqrt(h * h + edges[b + 1] * edges[b + 1]));
    const double p = omega / (4 * M_PI);
    EXPECT_NEAR(double(counts[b]), n * p, 5 * std::sqrt(n * p * (1 - p)))
        << "annulus " << edges[b] << " to " << edges[b + 1] << " m";
  }
}

// Visits commit on a writer thread while the next visit reads; the map grows from the writer's
// transaction (waiting for the reader to end). Started from a map barely larger than the
// generated building, the trace grows it twice and stores exactly what a trace with room to
// spare stores.
TEST(Tracer, MapGrowsDuringATraceAndStoresTheSame) {
  TempDir tmp;
  auto reference = GeneratedBuilding(tmp.Sub("reference"), "lshape");
  auto small = GeneratedBuilding(tmp.Sub("small"), "lshape");
  small.reset();
  BuildingOpenOptions tiny;
  tiny.initial_map_bytes = 1 << 20;  // the file's size and a half win: about 10 MiB for L-Shape
  ASSERT_OK(BuildingDb::Open(tmp.Sub("small"), tiny, &small));
  const uint64_t map_before = small->env().map_bytes();
  TraceOptions o;
  // 4.2 M impacts, about 100 MB of blocks: the map grows from 6 MiB to 64 MiB (the first
  // growth's minimum) and then to 128 MiB.
  o.photons_per_light = 50000;
  o.threads = 2;
  TraceSummary sr, ss;
  ASSERT_OK(TraceBuilding(*reference, o, &sr));
  ASSERT_OK(TraceBuilding(*small, o, &ss));
  EXPECT_GE(small->env().growths(), 2)
      << "map " << map_before << " -> " << small->env().map_bytes();
  BuildingDigest a, b;
  ASSERT_OK(ComputeDigest(*reference, &a));
  ASSERT_OK(ComputeDigest(*small, &b));
  EXPECT_EQ(a.ToString(), b.ToString());
  EXPECT_EQ(a.impact_count, sr.impacts);
  RoomStats t = TotalStats(*small);
  EXPECT_EQ(t.emitted_paths, t.absorbed_paths + t.escaped_paths + t.capped_paths);
}

// The map grows while the scheduler's thread would wait for the write in flight: a visit whose
// photons and the in-flight write's pass max_photons_per_visit waits for that write, so that two
// visits' results are never in memory together, and the write may be growing the map, which waits
// for every transaction to end. The wait must come before the visit's read transaction, or each
// waits for the other. With 50,000 photons per light and visits of at most 60,000, most visits
// take a lit room's lights whole, the next visit is of another room, and the map grows from
// about 10 MiB to 128 MiB meanwhile; under a watchdog the trace ends and stores what a trace with
// room to spare stores.
TEST(Tracer, NoHangWhenTheMapGrowsWhileAVisitWaitsForTheWriteInFlight) {
  TempDir tmp;
  auto reference = GeneratedBuilding(tmp.Sub("reference"), "lshape");
  auto small = GeneratedBuilding(tmp.Sub("small"), "lshape");
  small.reset();
  BuildingOpenOptions tiny;
  tiny.initial_map_bytes = 1 << 20;
  ASSERT_OK(BuildingDb::Open(tmp.Sub("small"), tiny, &small));
  TraceOptions o;
  o.photons_per_light = 50000;
  o.threads = 2;
  o.max_photons_per_visit = 60000;
  TraceSummary sr, ss;
  ASSERT_OK(TraceBuilding(*reference, o, &sr));
  {
    Watchdog watchdog(120, "a trace whose map grows during its visits");
    ASSERT_OK(TraceBuilding(*small, o, &ss));
  }
  EXPECT_GE(small->env().growths(), 2);
  BuildingDigest a, b;
  ASSERT_OK(ComputeDigest(*reference, &a));
  ASSERT_OK(ComputeDigest(*small, &b));
  EXPECT_EQ(a.ToString(), b.ToString());
}

TEST(Tracer, LedgerIsExactOnLShape) {
  TempDir tmp;
  auto db = GeneratedBuilding(tmp.Sub("lshape"), "lshape");
  TraceOptions o;
  o.photons_per_light = 5000;
  TraceSummary sum;
  Status s = TraceBuilding(*db, o, &sum);
  ASSERT_OK(s);
  std::vector<RoomStats> rooms;
  RoomStats total = TotalStats(*db, &rooms);
  EXPECT_EQ(total.emitted_paths, uint64_t(o.photons_per_light) * db->meta().light_count);
  EXPECT_EQ(total.emitted_paths, total.absorbed_paths + total.escaped_paths + total.capped_paths);
  EXPECT_EQ(PendingRecords(*db), 0u);
  EXPECT_GT(total.photons_out, 0u);
  for (uint32_t r = 0; r < rooms.size(); ++r) {
    for (const NeighbourFlow& f : rooms[r].neighbours) {
      ASSERT_LT(f.room, rooms.size());
      uint64_t back_in = 0;
      for (const NeighbourFlow& g : rooms[f.room].neighbours) {
        if (g.room == r) back_in = g.photons_in;
      }
      EXPECT_EQ(f.photons_out, back_in) << "room " << r << " -> " << f.room;
    }
  }
  // A second run finds nothing left to do.
  ASSERT_OK(TraceBuilding(*db, o, &sum));
  EXPECT_TRUE(sum.already_complete);
  // Other settings without --restart are refused, and nothing changes.
  o.photons_per_light = 6000;
  s = TraceBuilding(*db, o, &sum);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("--restart"), std::string::npos);
  RoomStats again = TotalStats(*db);
  EXPECT_EQ(again.impacts, total.impacts);
}

}  // namespace
}  // namespace cellar
