#include "tracer/plan.h"

#include <chrono>
#include <deque>

#include "schema/room_work.h"

namespace cellar {
namespace {

// Marks every room connected through `neighbours` to a room with seed[r] set (seeds included).
std::vector<bool> Closure(const std::vector<std::vector<uint32_t>>& neighbours,
                          const std::vector<bool>& seed) {
  std::vector<bool> out = seed;
  std::deque<uint32_t> todo;
  for (uint32_t r = 0; r < seed.size(); ++r) {
    if (seed[r]) todo.push_back(r);
  }
  while (!todo.empty()) {
    const uint32_t r = todo.front();
    todo.pop_front();
    for (uint32_t n : neighbours[r]) {
      if (!out[n]) {
        out[n] = true;
        todo.push_back(n);
      }
    }
  }
  return out;
}

}  // namespace

bool RoomHasMirrors(const Room& room) {
  bool any = false;
  for (const Material& m : room.materials) any |= m.kind == MaterialKind::kMirror;
  if (!any) return false;
  for (uint16_t m : room.triangle_material) {
    if (m != kPortalMaterial && room.materials[m].kind == MaterialKind::kMirror) return true;
  }
  return false;
}

bool RoomHasOutside(const Room& room) {
  for (const Material& m : room.materials) {
    if (m.kind == MaterialKind::kOutside) return true;
  }
  return false;
}

Status ComputeScenePlan(const Transaction& txn, const BuildingTables& t, uint32_t room_count,
                        ScenePlan* plan) {
  const auto start = std::chrono::steady_clock::now();
  *plan = ScenePlan();
  plan->rooms.resize(room_count);
  // The portal graph, made symmetric: a photon can cross a portal either way, and a one-sided
  // portal (a damaged building) must not make the plan less conservative.
  std::vector<std::vector<uint32_t>> neighbours(room_count);
  std::vector<bool> emitting(room_count, false), reflecting_mirror(room_count, false);
  for (uint32_t r = 0; r < room_count; ++r) {
    RoomFacts facts;
    Status s = ReadRoomFacts(txn, t, r, &facts);
    if (s.IsNotFound()) {
      // A database generated before rooms had facts: decode the room itself.
      RoomRecordSize size;
      CELLAR_RETURN_IF_ERROR(ReadRoomRecordSize(txn, t, r, &size));
      plan->compressed_bytes += size.stored_bytes;
      plan->decoded_bytes += size.decoded_bytes;
      plan->decoded_rooms++;
      Room room;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t, r, &room));
      facts = FactsOfRoom(room);
    } else {
      CELLAR_RETURN_IF_ERROR(s);
    }

    RoomPlan& p = plan->rooms[r];
    p.id = r;
    p.name = std::move(facts.name);
    p.lights = facts.lights;
    p.emitting_lights = facts.emitting_lights;
    p.portals = uint32_t(facts.portal_neighbours.size());
    for (uint32_t n : facts.portal_neighbours) {
      if (n >= room_count || n == r) {
        return Status::Corruption("room " + std::to_string(r) + " has a portal to room " +
                                  std::to_string(n) + ", which is not another room");
      }
      neighbours[r].push_back(n);
      neighbours[n].push_back(r);
    }
    p.mirror_triangles = facts.mirror_triangles;
    p.reflects = facts.reflects;
    reflecting_mirror[r] = facts.reflecting_mirror;
    emitting[r] = p.emitting_lights > 0;
    plan->light_count += p.lights;
    plan->emitting_light_count += p.emitting_lights;
  }

  const std::vector<bool> reached = Closure(neighbours, emitting);
  std::vector<bool> sources(room_count, false);
  for (uint32_t r = 0; r < room_count; ++r) sources[r] = reached[r] && reflecting_mirror[r];
  const std::vector<bool> caustic = Closure(neighbours, sources);
  for (uint32_t r = 0; r < room_count; ++r) {
    RoomPlan& p = plan->rooms[r];
    p.reached = reached[r];
    p.specular_source = sources[r];
    p.may_receive_caustics = caustic[r];
    plan->reached_rooms += p.reached ? 1 : 0;
    plan->mirror_rooms += p.mirror_triangles > 0 ? 1 : 0;
    plan->specular_source_rooms += p.specular_source ? 1 : 0;
    plan->caustic_rooms += p.may_receive_caustics ? 1 : 0;
    plan->reflecting_rooms += p.reached && p.reflects ? 1 : 0;
  }
  plan->indirect = plan->reflecting_rooms > 0;
  plan->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::OK();
}

Status ComputeScenePlan(BuildingDb& db, ScenePlan* plan) {
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  return ComputeScenePlan(txn, db.tables(), db.meta().room_count, plan);
}

}  // namespace cellar
