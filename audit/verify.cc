#include "audit/verify.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "engine/coding.h"
#include "engine/read_ahead.h"
#include "schema/room_codec.h"
// schema/ lets verify read its private key and record layouts (scripts/check-includes, FRIENDS).
#include "schema/block_scan.h"
#include "schema/keys.h"
#include "schema/record_format.h"

namespace cellar {
namespace {

bool Finite3(const float* v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}
bool Finite3(const double* v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}
bool Finite(Vec3f v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool Finite(Vec3d v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool NonNegative3(const float* v) { return v[0] >= 0 && v[1] >= 0 && v[2] >= 0; }

std::string Num(uint64_t n) { return std::to_string(n); }

std::string Vec(const float* v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", double(v[0]), double(v[1]), double(v[2]));
  return buf;
}

// The first problem of a light (as stored in a room or a light visibility record), or "".
std::string LightProblem(const Light& l) {
  const float* power = &l.power.x;
  if (!Finite(l.position) || !Finite(l.edge_u) || !Finite(l.edge_v)) {
    return "light " + Num(l.id) + " has a non-finite position or edge";
  }
  if (!Finite3(power)) return "light " + Num(l.id) + " has a non-finite power " + Vec(power);
  if (!NonNegative3(power)) return "light " + Num(l.id) + " has a negative power " + Vec(power);
  return "";
}

// What the verifier keeps of a room once its record is checked.
struct RoomSummary {
  bool present = false;
  RoomFacts facts;                   // as computed from the room's record
  Bounds3f bounds;                   // room-local, of its vertices
  std::vector<uint32_t> neighbours;  // of its portals, sorted, unique
  uint32_t lights = 0;
  uint32_t triangles = 0;
  bool LeadsTo(uint32_t room) const {
    return std::binary_search(neighbours.begin(), neighbours.end(), room);
  }
};

class Verifier {
 public:
  Verifier(BuildingDb& db, VerifyReport* report)
      : db_(db), t_(db.tables()), report_(report), room_count_(db.meta().room_count) {}

  Status Run();

 private:
  using Visit = std::function<void(ByteView key, ByteView value, const std::string& where)>;

  void Problem(const Table& table, const std::string& where, std::string what) {
    report_->problems.push_back(VerifyProblem{table.name(), where, std::move(what)});
  }
  void ProblemAtKey(const Table& table, ByteView key, std::string what) {
    Problem(table, Transaction::Where(table, key), std::move(what));
  }
  // A Status of a decoder: its message without the leading "where: " when it has one.
  static std::string MessageAt(const std::string& where, const Status& s) {
    std::string m = s.message();
    if (m.compare(0, where.size() + 2, where + ": ") == 0) m = m.substr(where.size() + 2);
    return m;
  }
  void Problem(const Table& table, const std::string& where, const Status& s) {
    Problem(table, where, MessageAt(where, s));
  }

  // Visits every value of `table` in key order; a failure of LMDB itself (a damaged page) is a
  // problem of the table, reported after the values read before it were checked. The values are
  // listed first (a cursor reads their B-tree pages, not their own) and their pages asked for a
  // slice ahead of the checks (engine/read_ahead.h; the database is opened without readahead).
  void ForEach(const Table& table, const Visit& visit,
               const std::function<void()>& slice_done = nullptr) {
    std::vector<std::pair<ByteView, ByteView>> records;
    Status s =
        rt_.ForEachWithPrefix(table, ByteView(), [&](ByteView key, MappedBytes value, bool*) {
          records.emplace_back(key, value.bytes());
          return Status::OK();
        });
    ForEachSliceReadAhead(
        rt_, records.size(), [&](size_t i) { return records[i].second; },
        [&](size_t begin, size_t end) {
          for (size_t i = begin; i < end; ++i) {
            report_->records++;
            visit(records[i].first, records[i].second, Transaction::Where(table, records[i].first));
          }
          if (slice_done) slice_done();
        });
    if (!s.ok()) Problem(table, table.name(), "cannot be read to the end: " + s.ToString());
  }

  // Checks framing and checksum; on failure records the problem and returns false.
  bool Decode(const Table& table, const std::string& where, ByteView value,
              const RecordFormat& format, ByteView* payload, uint16_t* version = nullptr) {
    Status s = DecodeRecord(value, format.expect, where, &scratch_, payload, version);
    if (!s.ok()) Problem(table, where, s);
    return s.ok();
  }

  bool RoomOfKey(const Table& table, ByteView key, bool with_seq, uint32_t* room) {
    uint64_t seq;
    const bool parsed = with_seq ? ParseRoomSeqKey(key, room, &seq) : ParseRoomKey(key, room);
    if (!parsed) {
      ProblemAtKey(table, key, with_seq ? "not a room+sequence key" : "not a room key");
      return false;
    }
    if (*room >= room_count_) {
      ProblemAtKey(table, key, NotARoom(*room));
      return false;
    }
    return true;
  }
  std::string NotARoom(uint32_t room) const {
    return "room " + Num(room) + " is not a room of this building (" + Num(room_count_) + " rooms)";
  }

  void CheckMeta();
  void CheckRooms();
  void CheckRoomFacts(ByteView key, ByteView value, const std::string& where, uint32_t id);
  void CheckGrids();
  void CheckPending();
  void CheckImpacts();
  void CheckMaps();
  void CheckRays();
  void CheckLightVisibility();
  void CheckRun();
  void CheckStats();

  BuildingDb& db_;
  const BuildingTables& t_;
  VerifyReport* report_;
  const uint32_t room_count_;
  ReadTransaction rt_;
  DecodeScratch scratch_;

  std::vector<RoomSummary> rooms_;
  std::vector<uint64_t> impacts_;          // per room, in impact blocks
  std::vector<uint64_t> caustic_impacts_;  // per room, of impacts_, flagged kImpactCausticFlag
  std::vector<uint64_t> in_maps_;  // per room, photons in maps that consumed its impact blocks
  std::vector<uint64_t> pending_;  // per room, photons waiting to enter it
  std::map<std::pair<uint32_t, uint32_t>, uint64_t> waiting_;  // (to, from) -> photons
  std::vector<uint64_t> progress_;                             // per room, photons emitted
  std::vector<bool> has_progress_;
  TraceConfig config_;
  ImpactBlockScratch impact_scratch_;  // reused across impact blocks
};

Status Verifier::Run() {
  CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&rt_));
  rooms_.assign(room_count_, RoomSummary());
  impacts_.assign(room_count_, 0);
  caustic_impacts_.assign(room_count_, 0);
  in_maps_.assign(room_count_, 0);
  pending_.assign(room_count_, 0);
  progress_.assign(room_count_, 0);
  has_progress_.assign(room_count_, false);
  // Order matters: rooms first (bounds, portals), run (config) before pending and stats, impacts
  // and pending before maps and stats.
  CheckMeta();
  CheckRooms();
  CheckGrids();
  CheckRun();
  CheckPending();
  CheckImpacts();
  CheckMaps();
  CheckRays();
  CheckLightVisibility();
  CheckStats();
  return Status::OK();
}

void Verifier::CheckMeta() {
  const Table& t = t_.meta;
  const std::string view_prefix = ViewKey("");
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    ByteView payload;
    const std::string k = key.ToString();
    if (k == kBuildingMetaKey) {
      if (!Decode(t, where, value, kBuildingMetaFormat, &payload)) return;
      BuildingMeta m;
      Status s = DecodeBuildingMeta(payload, &m);
      if (!s.ok()) return Problem(t, where, s);
      if (!Finite(m.bounds_lo) || !Finite(m.bounds_hi)) {
        return Problem(t, where, "building bounds are not finite");
      }
    } else if (k.compare(0, view_prefix.size(), view_prefix) == 0) {
      if (!Decode(t, where, value, kViewFormat, &payload)) return;
      View v;
      Status s = DecodeView(payload, &v);
      if (!s.ok()) return Problem(t, where, s);
      if (!Finite(v.eye) || !Finite(v.target) || !Finite(v.up) ||
          !std::isfinite(v.vertical_fov_degrees)) {
        return Problem(t, where, "view '" + v.name + "' has a non-finite camera");
      }
      if (v.room >= room_count_) {
        return Problem(
            t, where,
            "view '" + v.name + "' is in room " + Num(v.room) + " of " + Num(room_count_));
      }
    } else {
      Problem(t, where, "unknown key");
    }
  });
}

// A room's facts must be what its record says: the plan trusts them instead of the geometry. The
// room's own key sorts just before its facts key, so its record was checked already.
void Verifier::CheckRoomFacts(ByteView key, ByteView value, const std::string& where, uint32_t id) {
  const Table& t = t_.rooms;
  if (id >= room_count_) {
    return ProblemAtKey(t, key,
                        "facts of room " + Num(id) + ", which is not a room of this building (" +
                            Num(room_count_) + " rooms)");
  }
  ByteView payload;
  uint16_t version = 0;
  if (!Decode(t, where, value, kRoomFactsFormat, &payload, &version)) return;
  RoomFacts facts;
  Status s = DecodeRoomFacts(payload, &facts, version);
  if (!s.ok()) return Problem(t, where, s);
  if (!rooms_[id].present) return;  // missing or damaged: reported with the room
  RoomFacts expected = rooms_[id].facts;
  if (version < 2) expected.light_powers.clear();  // format 1 has none
  if (facts != expected) {
    Problem(t, where, "the facts do not match room " + Num(id) + "'s record");
  }
}

void Verifier::CheckRooms() {
  const Table& t = t_.rooms;
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    uint32_t id;
    if (ParseRoomFactsKey(key, &id)) return CheckRoomFacts(key, value, where, id);
    if (!RoomOfKey(t, key, false, &id)) return;
    ByteView payload;
    uint16_t version = 0;
    if (!Decode(t, where, value, kRoomFormat, &payload, &version)) return;
    Room room;
    Status s = DecodeRoom(payload, &room, version);  // Validate() included
    if (!s.ok()) return Problem(t, where, s);
    if (room.id != id) return Problem(t, where, "holds room " + Num(room.id));
    if (!Finite(room.origin)) return Problem(t, where, "room origin is not finite");
    for (size_t i = 0; i < room.vertices.size(); ++i) {
      if (!Finite(room.vertices[i])) {
        return Problem(t, where, "vertex " + Num(i) + " is not finite");
      }
    }
    for (const Light& l : room.lights) {
      std::string p = LightProblem(l);
      if (!p.empty()) return Problem(t, where, p);
    }
    for (const Material& m : room.materials) {
      if (!Finite(m.emission) || !Finite(m.albedo)) {
        return Problem(t, where, "material '" + m.name + "' is not finite");
      }
    }
    RoomSummary& sum = rooms_[id];
    sum.present = true;
    sum.facts = FactsOfRoom(room);
    sum.lights = uint32_t(room.lights.size());
    sum.triangles = uint32_t(room.triangles.size());
    for (Vec3f v : room.vertices) sum.bounds.Extend(v);
    for (const Portal& p : room.portals) {
      if (p.neighbour >= room_count_ || p.neighbour == id) {
        Problem(t, where,
                "portal to room " + Num(p.neighbour) + ", which is not another room of the " +
                    Num(room_count_));
        continue;
      }
      sum.neighbours.push_back(p.neighbour);
    }
    std::sort(sum.neighbours.begin(), sum.neighbours.end());
    sum.neighbours.erase(std::unique(sum.neighbours.begin(), sum.neighbours.end()),
                         sum.neighbours.end());
    report_->rooms++;
  });
  for (uint32_t r = 0; r < room_count_; ++r) {
    if (!rooms_[r].present) {
      // Missing, or damaged (reported above): only the missing ones are new problems.
      MappedBytes v;
      if (rt_.Get(t, RoomKey(r), &v).IsNotFound()) {
        ProblemAtKey(t, RoomKey(r), "room " + Num(r) + " is missing");
      }
      continue;
    }
    for (uint32_t n : rooms_[r].neighbours) {
      if (rooms_[n].present && !rooms_[n].LeadsTo(r)) {
        ProblemAtKey(t, RoomKey(r),
                     "portal to room " + Num(n) + " has no portal back (room " + Num(n) +
                         " has no portal to room " + Num(r) + ")");
      }
    }
  }
}

void Verifier::CheckGrids() {
  const Table& t = t_.grids;
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    uint32_t id;
    if (!RoomOfKey(t, key, false, &id)) return;
    ByteView payload;
    uint16_t version = 0;
    if (!Decode(t, where, value, kGridFormat, &payload, &version)) return;
    RoomGrid g;
    Status s = DecodeRoomGrid(payload, &g, version);
    if (!s.ok()) return Problem(t, where, s);
    if (g.room != id) return Problem(t, where, "holds the grid of room " + Num(g.room));
    if (rooms_[id].present && g.triangle_count != rooms_[id].triangles) {
      Problem(t, where,
              "grid for " + Num(g.triangle_count) + " triangles, room has " +
                  Num(rooms_[id].triangles));
    }
  });
}

void Verifier::CheckRun() {
  const Table& t = t_.run;
  // The configuration first: emission progress is checked against photons_per_light.
  {
    MappedBytes v;
    Status s = rt_.Get(t, std::string(kRunConfigKey), &v);
    if (s.ok()) {
      const std::string where = Transaction::Where(t, std::string(kRunConfigKey));
      ByteView payload;
      uint16_t version = 0;
      if (Decode(t, where, v.bytes(), kTraceConfigFormat, &payload, &version)) {
        Status d = DecodeTraceConfig(payload, &config_, version);
        if (d.ok()) {
          report_->traced = true;
        } else {
          Problem(t, where, d);
        }
      }
    } else if (!s.IsNotFound()) {
      Problem(t, t.name(), s.ToString());
    }
  }
  const std::string emit_prefix = "emit/";
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    const std::string k = key.ToString();
    if (k == kRunConfigKey) return;  // checked above
    if (k == kLightRayProgressKey) {
      ByteView payload;
      if (!Decode(t, where, value, kLightRayProgressFormat, &payload)) return;
      LightRayProgress p;
      Status s = DecodeLightRayProgress(payload, &p);
      if (!s.ok()) return Problem(t, where, s);
      if (p.next_room > room_count_) {
        return Problem(
            t, where,
            "light rays traced up to room " + Num(p.next_room) + " of " + Num(room_count_));
      }
      return;
    }
    if (k.size() != emit_prefix.size() + kRoomKeySize || k.compare(0, 5, emit_prefix) != 0) {
      return Problem(t, where, "unknown key");
    }
    const uint32_t room = GetBigEndian32(key.data() + emit_prefix.size());
    if (room >= room_count_) {
      return Problem(t, where,
                     "emission progress of room " + Num(room) + " of " + Num(room_count_));
    }
    ByteView payload;
    if (!Decode(t, where, value, kEmissionProgressFormat, &payload)) return;
    EmissionProgress e;
    Status s = DecodeEmissionProgress(payload, &e);
    if (!s.ok()) return Problem(t, where, s);
    if (rooms_[room].present && e.emitted.size() != rooms_[room].lights) {
      return Problem(t, where,
                     "emission progress of " + Num(e.emitted.size()) + " lights, room has " +
                         Num(rooms_[room].lights));
    }
    uint64_t sum = 0;
    for (size_t l = 0; l < e.emitted.size(); ++l) {
      if (report_->traced && e.emitted[l] > config_.photons_per_light) {
        return Problem(t, where,
                       "light " + Num(l) + " emitted " + Num(e.emitted[l]) + " photons of " +
                           Num(config_.photons_per_light));
      }
      sum += e.emitted[l];
    }
    progress_[room] = sum;
    has_progress_[room] = true;
  });
}

void Verifier::CheckPending() {
  const Table& t = t_.pending;
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    uint32_t room;
    if (!RoomOfKey(t, key, true, &room)) return;
    std::vector<PendingPhoton> fallback;
    MappedArray<PendingPhoton> block;
    Status s = DecodeBlock(value, kPendingBlockFormat, where, &fallback, &block);
    if (!s.ok()) return Problem(t, where, s);
    // Counted once the block decodes (see CheckImpacts); a photon from a room that is not a
    // neighbour counts for no portal.
    for (const PendingPhoton& p : block) {
      if (p.from_room < room_count_) waiting_[{room, p.from_room}]++;
    }
    pending_[room] += block.size();
    report_->pending_photons += block.size();
    for (size_t i = 0; i < block.size(); ++i) {
      const PendingPhoton& p = block[i];
      auto who = [i] { return "photon " + Num(i); };  // named only when there is a problem
      if (!Finite3(p.position)) return Problem(t, where, who() + ": position is not finite");
      if (!Finite3(p.direction)) return Problem(t, where, who() + ": direction is not finite");
      const double len = std::sqrt(double(p.direction[0]) * p.direction[0] +
                                   double(p.direction[1]) * p.direction[1] +
                                   double(p.direction[2]) * p.direction[2]);
      if (std::abs(len - 1.0) > 1e-3) {
        return Problem(
            t, where,
            who() + ": direction is not a unit vector (length " + std::to_string(len) + ")");
      }
      if (!Finite3(p.power) || !NonNegative3(p.power)) {
        return Problem(t, where, who() + ": power " + Vec(p.power) + " is not finite and >= 0");
      }
      if (p.from_room >= room_count_ || p.from_room == room) {
        return Problem(
            t, where,
            who() + ": comes from room " + Num(p.from_room) + ", which is not another room");
      }
      if (rooms_[p.from_room].present && !rooms_[p.from_room].LeadsTo(room)) {
        return Problem(t, where,
                       who() + ": comes from room " + Num(p.from_room) +
                           ", which has no portal to room " + Num(room));
      }
    }
  });
}

void Verifier::CheckImpacts() {
  const Table& t = t_.impacts;
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    uint32_t room;
    if (!RoomOfKey(t, key, true, &room)) return;
    MappedArray<PhotonImpact> block;
    ImpactBlockCoding coding;
    Status s = DecodeImpactBlock(value, where, &impact_scratch_, &block, &coding);
    if (!s.ok()) return Problem(t, where, s);
    if (report_->traced && coding.layout != config_.impact_layout) {
      return Problem(t, where,
                     std::string("block in layout ") + ImpactLayoutName(coding.layout) +
                         ", the trace configuration says " +
                         ImpactLayoutName(config_.impact_layout));
    }
    // Counted once the block decodes, so that a bad value in it is reported alone (the statistics
    // and the map still agree with the block's size).
    impacts_[room] += block.size();
    report_->impacts += block.size();
    const RoomSummary& r = rooms_[room];
    Bounds3f b = r.bounds;
    if (r.present && !b.Empty()) {
      // Impacts are computed in float, room-local: allow a millimetre plus float noise.
      const float extent = MaxComponent(b.hi - b.lo);
      const float tol = 1e-3f + 1e-5f * extent;
      b.lo = b.lo - Vec3f(tol, tol, tol);
      b.hi = b.hi + Vec3f(tol, tol, tol);
    }
    for (size_t i = 0; i < block.size(); ++i) {
      const PhotonImpact& p = block[i];
      // Named only when there is a problem: a string per impact was a quarter of the check.
      auto who = [i] { return "impact " + Num(i); };
      if (!Finite3(p.position)) {
        return Problem(t, where, who() + ": position " + Vec(p.position) + " is not finite");
      }
      const Vec3f power = DecodeRgbe(p.power);
      if (!Finite(power)) return Problem(t, where, who() + ": power is not finite");
      // The caustic flag aside, the kd byte of an unsorted impact is 0..3.
      if ((p.kd_axis & uint8_t(~kImpactCausticFlag)) > kKdLeaf) {
        return Problem(t, where, who() + ": kd axis " + Num(p.kd_axis) + " is not 0..3");
      }
      caustic_impacts_[room] += (p.kd_axis & kImpactCausticFlag) ? 1 : 0;
      if (r.present && !b.Empty()) {
        for (int a = 0; a < 3; ++a) {
          if (!(p.position[a] >= b.lo[a] && p.position[a] <= b.hi[a])) {
            return Problem(t, where,
                           who() + ": position " + Vec(p.position) + " is outside room " +
                               Num(room) + "'s bounds " + Vec(&r.bounds.lo.x) + " - " +
                               Vec(&r.bounds.hi.x));
          }
        }
      }
    }
  });
}

// The first node of a heap-ordered array that breaks the left-balanced kd-tree property
// (render/photon_map.h), described in *what; true when there is none. Each node is checked against
// the split planes of all its ancestors, which is the property itself, in O(n) time and O(depth)
// memory.
bool CheckKdTree(const PhotonNode* nodes, uint64_t count, std::string* what) {
  for (uint64_t i = 0; i < count; ++i) {
    const bool leaf = 2 * i + 1 >= count;
    const uint8_t axis = nodes[i].kd_axis();
    if (leaf != (axis == kKdLeaf)) {
      *what = "node " + Num(i) + " has kd axis " + Num(axis) + " but is " +
              (leaf ? "a leaf" : "an inner node");
      return false;
    }
  }
  // The order is checked on the quantized coordinates, which the decoded positions follow.
  struct Frame {
    uint64_t node;
    uint32_t lo[3], hi[3];
  };
  std::vector<Frame> stack;
  if (count > 0)
    stack.push_back(Frame{0, {0, 0, 0}, {kNodeCoordMax, kNodeCoordMax, kNodeCoordMax}});
  while (!stack.empty()) {
    Frame f = stack.back();
    stack.pop_back();
    const PhotonNode& p = nodes[f.node];
    for (int a = 0; a < 3; ++a) {
      if (!(p.q(a) >= f.lo[a] && p.q(a) <= f.hi[a])) {
        *what = "node " + Num(f.node) + " lies on the wrong side of an ancestor's split on axis " +
                Num(a) + " (not a kd-tree)";
        return false;
      }
    }
    if (p.kd_axis() == kKdLeaf) continue;
    const int a = p.kd_axis();
    Frame left = f, right = f;
    left.node = 2 * f.node + 1;
    left.hi[a] = p.q(a);
    right.node = 2 * f.node + 2;
    right.lo[a] = p.q(a);
    if (right.node < count) stack.push_back(right);
    stack.push_back(left);
  }
  return true;
}

void Verifier::CheckMaps() {
  const Table& t = t_.maps;
  // Chunk records seen, per (room, caustic), and the chunks each map says it has.
  std::map<std::pair<uint32_t, bool>, std::vector<uint32_t>> chunks_seen;
  std::map<std::pair<uint32_t, bool>, uint32_t> chunks_expected;
  // The records of one read-ahead slice, read in key order (LMDB's transaction is this thread's),
  // their kd-trees and powers then checked in parallel (most of verify's time on a mapped
  // building), and their outcome counted and reported in key order again.
  struct MapRecord {
    std::string where;
    std::optional<std::string> problem;  // found while reading: reported, nothing counted
    bool chunk = false;                  // a chunk record: counted in chunks_seen
    uint32_t room = 0, index = 0;
    bool caustic = false;
    PhotonMapView view;
    std::unique_ptr<PhotonMapMemory> memory;
    std::optional<std::string> tree_problem;  // set by the parallel check
  };
  std::vector<MapRecord> slice;
  auto read = [&](ByteView key, ByteView value, const std::string& where) {
    // A room's global map is under its room key, its caustic map under CausticMapKey, the
    // chunks of either under MapChunkKey (read, and checked, with their map).
    MapRecord& r = slice.emplace_back();
    r.where = where;
    uint32_t room;
    if (ParseMapChunkKey(key, &room, &r.caustic, &r.index)) {
      r.chunk = true;
      r.room = room;
      if (room >= room_count_) r.problem = NotARoom(room);
      return;
    }
    r.caustic = ParseCausticMapKey(key, &room);
    if (!r.caustic && !ParseRoomKey(key, &room)) {
      r.problem = "not a room key";
      return;
    }
    if (room >= room_count_) {
      r.problem = NotARoom(room);
      return;
    }
    r.room = room;
    ByteView payload;
    Status s = DecodeRecord(value, kPhotonMapFormat.expect, where, &scratch_, &payload, nullptr);
    if (s.ok()) {
      r.memory = std::make_unique<PhotonMapMemory>();
      s = r.caustic ? ReadCausticMap(rt_, t_, room, r.memory.get(), &r.view)
                    : ReadPhotonMap(rt_, t_, room, r.memory.get(), &r.view);
    }
    if (!s.ok()) {
      r.problem = MessageAt(where, s);
      r.memory.reset();
    }
  };
  auto check_trees = [&](MapRecord& r) {
    if (r.memory == nullptr) return;
    const PhotonMapHeader& h = r.view.header;
    std::string what;
    if (!CheckKdTree(r.view.nodes.data(), h.count, &what)) {
      r.tree_problem = std::move(what);
      return;
    }
    for (uint64_t i = 0; i < h.count; ++i) {
      if (!Finite(DecodeRgbe(r.view.nodes[i].power))) {
        r.tree_problem = "node " + Num(i) + " has a non-finite power";
        return;
      }
    }
  };
  auto count = [&](MapRecord& r) {
    if (r.problem) return Problem(t, r.where, *r.problem);
    if (r.chunk) {
      chunks_seen[{r.room, r.caustic}].push_back(r.index);
      return;
    }
    const uint32_t room = r.room;
    const bool caustic = r.caustic;
    const PhotonMapHeader& h = r.view.header;
    chunks_expected[{room, caustic}] = h.chunks;
    const bool consumed = (h.flags & kMapConsumedImpacts) != 0;
    if (consumed) {
      // The map holds the room's photons (its blocks were deleted when it was written): they
      // count for the ledger whatever else is wrong with it.
      in_maps_[room] += h.count;
      report_->impacts += h.count;
    }
    if (r.tree_problem) return Problem(t, r.where, *r.tree_problem);
    if (consumed) {
      if (impacts_[room] != 0) {
        return Problem(t, r.where,
                       "map consumed its room's impacts, but room " + Num(room) + " has " +
                           Num(impacts_[room]) + " in impact blocks");
      }
    } else {
      const uint64_t expected =
          caustic ? caustic_impacts_[room] : impacts_[room] - caustic_impacts_[room];
      if (h.count != expected) {
        return Problem(t, r.where,
                       std::string(caustic ? "caustic" : "photon") + " map of " + Num(h.count) +
                           " photons, room " + Num(room) + " has " + Num(expected) +
                           (caustic ? " caustic impacts" : " impacts (caustic ones aside)"));
      }
    }
    report_->maps++;
    report_->map_photons += h.count;
  };
  ForEach(t, read, [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, slice.size(), 1),
                      [&](const tbb::blocked_range<size_t>& range) {
                        for (size_t i = range.begin(); i != range.end(); ++i) check_trees(slice[i]);
                      });
    for (MapRecord& r : slice) count(r);
    slice.clear();
  });
  for (const auto& [map, indices] : chunks_seen) {
    const auto expected = chunks_expected.find(map);
    const uint32_t has = expected == chunks_expected.end() ? 0 : expected->second;
    for (uint32_t index : indices) {
      if (index < has) continue;
      Problem(t, Transaction::Where(t, MapChunkKey(map.first, map.second, index)),
              std::string("a chunk of no map: room ") + Num(map.first) + "'s " +
                  (map.second ? "caustic map" : "photon map") + " has " + Num(has) + " chunks");
    }
  }
}

void Verifier::CheckRays() {
  const Table& t = t_.rays;
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    uint32_t room;
    if (!RoomOfKey(t, key, true, &room)) return;
    std::vector<QueuedRay> fallback;
    MappedArray<QueuedRay> block;
    Status s = DecodeBlock(value, kRayBlockFormat, where, &fallback, &block);
    if (!s.ok()) return Problem(t, where, s);
    for (size_t i = 0; i < block.size(); ++i) {
      const QueuedRay& r = block[i];
      if (!Finite3(r.origin) || !Finite3(r.direction) || !Finite3(r.weight)) {
        return Problem(t, where, "ray " + Num(i) + " is not finite");
      }
      if (r.kind > uint16_t(RayKind::kGather) || r.from_room >= room_count_) {
        return Problem(
            t, where,
            "ray " + Num(i) + " has kind " + Num(r.kind) + ", from room " + Num(r.from_room));
      }
    }
  });
}

void Verifier::CheckLightVisibility() {
  const Table& t = t_.lightvis;
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    uint32_t room;
    if (!RoomOfKey(t, key, false, &room)) return;
    ByteView payload;
    uint16_t version = 0;
    if (!Decode(t, where, value, kLightVisibilityFormat, &payload, &version)) return;
    std::vector<VisibleLight> lights;
    Status s = DecodeLightVisibility(payload, &lights, version);
    if (!s.ok()) return Problem(t, where, s);
    for (const VisibleLight& v : lights) {
      if (v.room >= room_count_) {
        return Problem(t, where,
                       "light " + Num(v.light.id) + " of room " + Num(v.room) +
                           ", which is not a room of this building");
      }
      if (!Finite(v.room_origin)) return Problem(t, where, "a room origin is not finite");
      std::string p = LightProblem(v.light);
      if (!p.empty()) return Problem(t, where, p);
    }
  });
}

void Verifier::CheckStats() {
  const Table& t = t_.stats;
  std::vector<RoomStats> stats(room_count_);
  std::vector<bool> good(room_count_, true);  // false: the record is damaged, leave it out
  ForEach(t, [&](ByteView key, ByteView value, const std::string& where) {
    uint32_t room;
    if (!RoomOfKey(t, key, false, &room)) return;
    good[room] = false;
    ByteView payload;
    uint16_t version = 0;
    if (!Decode(t, where, value, kRoomStatsFormat, &payload, &version)) return;
    RoomStats& st = stats[room];
    Status s = DecodeRoomStats(payload, &st, version);
    if (!s.ok()) return Problem(t, where, s);
    for (double p : st.stored_power) {
      if (!std::isfinite(p) || p < 0) {
        return Problem(t, where, "stored power " + std::to_string(p) + " is not finite and >= 0");
      }
    }
    uint64_t hist = 0;
    for (uint64_t b : st.bounce_histogram) hist += b;
    if (hist != st.impacts) {
      return Problem(
          t, where,
          "bounce histogram counts " + Num(hist) + " impacts, statistics say " + Num(st.impacts));
    }
    const uint64_t ended = st.absorbed_paths + st.escaped_paths + st.capped_paths + st.exited_paths;
    if (version >= 2) {
      uint64_t paths = 0;
      for (uint64_t b : st.path_hits_histogram) paths += b;
      if (paths != ended) {
        return Problem(
            t, where,
            "path histogram counts " + Num(paths) + " paths, " + Num(ended) + " ended here");
      }
    }
    uint64_t in = 0, out = 0;
    for (size_t i = 0; i < st.neighbours.size(); ++i) {
      const NeighbourFlow& f = st.neighbours[i];
      if (f.room >= room_count_ || f.room == room ||
          (i > 0 && f.room <= st.neighbours[i - 1].room)) {
        return Problem(t, where, "neighbour " + Num(f.room) + " is not another room, in order");
      }
      in += f.photons_in;
      out += f.photons_out;
    }
    if (in != st.photons_in || out != st.photons_out) {
      return Problem(t, where,
                     Num(st.photons_in) + " photons in and " + Num(st.photons_out) +
                         " out, neighbours sum to " + Num(in) + " and " + Num(out));
    }
    good[room] = true;
  });
  RoomStats total;
  for (uint32_t r = 0; r < room_count_; ++r) {
    const std::string key = RoomKey(r);
    if (!good[r]) continue;
    const RoomStats& st = stats[r];
    total.Add(st);
    if (st.impacts != impacts_[r] + in_maps_[r]) {
      ProblemAtKey(t, key,
                   "statistics say " + Num(st.impacts) + " impacts, impact blocks hold " +
                       Num(impacts_[r]) + " and maps that consumed them " + Num(in_maps_[r]));
    }
    if (st.emitted_paths != progress_[r]) {
      ProblemAtKey(t, key,
                   "statistics say " + Num(st.emitted_paths) +
                       " photons emitted, emission progress " +
                       (has_progress_[r] ? "says " + Num(progress_[r]) : std::string("is absent")));
    }
    for (const NeighbourFlow& f : st.neighbours) {
      if (rooms_[r].present && !rooms_[r].LeadsTo(f.room)) {
        ProblemAtKey(t, key, "photons flow to room " + Num(f.room) + " without a portal to it");
      }
    }
  }
  for (uint32_t a = 0; a < room_count_; ++a) {
    if (!good[a]) continue;
    for (const NeighbourFlow& f : stats[a].neighbours) {
      const uint32_t b = f.room;
      if (b >= room_count_ || !good[b]) continue;
      uint64_t in_b = 0;
      for (const NeighbourFlow& g : stats[b].neighbours) {
        if (g.room == a) in_b = g.photons_in;
      }
      auto w = waiting_.find({b, a});
      const uint64_t waiting = w == waiting_.end() ? 0 : w->second;
      if (f.photons_out != in_b + waiting) {
        ProblemAtKey(t, RoomKey(a),
                     Num(f.photons_out) + " photons out to room " + Num(b) + ", room " + Num(b) +
                         " took in " + Num(in_b) + " from it and " + Num(waiting) + " wait");
      }
    }
    // Photons in from a neighbour that never sent them.
    for (const NeighbourFlow& g : stats[a].neighbours) {
      if (g.photons_in == 0 || g.room >= room_count_ || !good[g.room]) continue;
      bool sent = false;
      for (const NeighbourFlow& f : stats[g.room].neighbours) sent |= f.room == a;
      if (!sent) {
        ProblemAtKey(
            t, RoomKey(a),
            Num(g.photons_in) + " photons in from room " + Num(g.room) + ", which sent none");
      }
    }
  }
  const bool all_good = std::all_of(good.begin(), good.end(), [](bool g) { return g; });
  const uint64_t ended =
      total.absorbed_paths + total.escaped_paths + total.capped_paths + total.exited_paths;
  if (all_good && total.emitted_paths != ended + report_->pending_photons) {
    Problem(t, t.name(),
            "ledger: " + Num(total.emitted_paths) + " emitted != " + Num(total.absorbed_paths) +
                " absorbed + " + Num(total.escaped_paths) + " escaped + " +
                Num(total.capped_paths) + " capped + " + Num(total.exited_paths) + " exited + " +
                Num(report_->pending_photons) + " waiting");
  }
}

}  // namespace

Status VerifyBuilding(BuildingDb& db, VerifyReport* report) {
  *report = VerifyReport();
  Verifier v(db, report);
  return v.Run();
}

}  // namespace cellar
