// Lights per room from each light-visibility method, for docs/results.md (Light visibility).
//
//   light_visibility_counts DB [SAMPLES]
//
// Prints, over the building's rooms, the mean and largest number of lights each room is shaded
// with (its own lights and those of other rooms found to reach it) from what `lightvis` holds,
// and, with SAMPLES, from the light rays alone (tracer/light_visibility.h with SAMPLES rays per
// portal, traced here in memory, nothing written) and from both merged. Trace DB with
// `--visibility-rays 0` for the photons' visibility alone in `lightvis`.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include "schema/building_db.h"
#include "tracer/light_visibility.h"
#include "tracer/plan.h"

namespace cellar {
namespace {

struct Tally {
  double sum = 0;
  size_t max = 0;
  void Add(size_t n) { sum += double(n), max = std::max(max, n); }
};

int Run(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: light_visibility_counts DB [SAMPLES]\n");
    return 2;
  }
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(argv[1], BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return std::fprintf(stderr, "%s\n", s.ToString().c_str()), 1;
  const uint32_t rooms = db->meta().room_count;
  ReadTransaction rt;
  s = db->env().BeginRead(&rt);
  ScenePlan plan;
  if (s.ok()) s = ComputeScenePlan(rt, db->tables(), rooms, &plan);
  if (!s.ok()) return std::fprintf(stderr, "%s\n", s.ToString().c_str()), 1;
  std::map<uint32_t, std::vector<VisibleLight>> found;
  LightRaySummary sum;
  double seconds = 0;
  const bool rays = argc == 3;
  if (rays) {
    LightRayOptions o;
    o.samples_per_portal = uint32_t(std::atoi(argv[2]));
    const auto t0 = std::chrono::steady_clock::now();
    s = TraceLightRays(rt, db->tables(), 0, rooms, o, &found, &sum);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!s.ok()) return std::fprintf(stderr, "%s\n", s.ToString().c_str()), 1;
  }
  Tally stored, by_rays, merged;
  uint64_t own_total = 0;
  for (uint32_t r = 0; r < rooms; ++r) {
    const size_t own = plan.rooms[r].lights;
    own_total += own;
    std::vector<VisibleLight> v;
    s = ReadLightVisibility(rt, db->tables(), r, &v);
    if (!s.ok()) return std::fprintf(stderr, "%s\n", s.ToString().c_str()), 1;
    std::set<uint32_t> ids;
    for (const VisibleLight& l : v) ids.insert(l.light.id);
    stored.Add(own + ids.size());
    const std::vector<VisibleLight>& f = found[r];
    by_rays.Add(own + f.size());
    for (const VisibleLight& l : f) ids.insert(l.light.id);
    merged.Add(own + ids.size());
  }
  std::printf("%u rooms, %llu lights\n", rooms, (unsigned long long)own_total);
  std::printf("lightvis as stored: %.2f lights per room (mean), %zu (max)\n", stored.sum / rooms,
              stored.max);
  if (rays) {
    std::printf("light rays alone (%s per portal): %.2f mean, %zu max; %llu rays, %llu room loads, "
                "%.1f s\n",
                argv[2], by_rays.sum / rooms, by_rays.max, (unsigned long long)sum.rays,
                (unsigned long long)sum.room_loads, seconds);
    std::printf("both merged: %.2f mean, %zu max\n", merged.sum / rooms, merged.max);
  }
  return 0;
}

}  // namespace
}  // namespace cellar

int main(int argc, char** argv) { return cellar::Run(argc, argv); }
