#include "modeler/luminaires.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "modeler/ies.h"
#include "schema/meta_records.h"

namespace cellar {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The ideal cosine emitter about the aim, as a table: I = cos(theta) from 0 to 90 degrees, which
// the table's interpolation (linear in cos theta) gives exactly from its two ends; rotationally
// symmetric; its total is pi.
std::shared_ptr<const IntensityTable> CosineTable() {
  static const std::shared_ptr<const IntensityTable> table = [] {
    std::shared_ptr<const IntensityTable> out;
    Status s = IntensityTable::Make({0, 90}, {0, 360}, {1, 0, 1, 0}, &out);
    (void)s;  // a fixed table that is valid
    return out;
  }();
  return table;
}

// Parses "key": [x, y, z] into *out, finite.
bool Vec3Of(const nlohmann::json& j, double out[3]) {
  if (!j.is_array() || j.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) return false;
    out[i] = j[i].get<double>();
    if (!std::isfinite(out[i])) return false;
  }
  return true;
}

double Dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Möller-Trumbore in double: whether the ray o + t d (t > 0) crosses the triangle.
bool Crosses(const Vec3d& o, const double d[3], const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double e1[3] = {b.x - a.x, b.y - a.y, b.z - a.z}, e2[3] = {c.x - a.x, c.y - a.y, c.z - a.z};
  const double p[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2],
                       d[0] * e2[1] - d[1] * e2[0]};
  const double det = Dot3(e1, p);
  if (std::abs(det) < 1e-18) return false;
  const double inv = 1 / det;
  const double s[3] = {o.x - a.x, o.y - a.y, o.z - a.z};
  const double u = Dot3(s, p) * inv;
  if (u < 0 || u > 1) return false;
  const double q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2],
                       s[0] * e1[1] - s[1] * e1[0]};
  const double v = Dot3(d, q) * inv;
  if (v < 0 || u + v > 1) return false;
  return Dot3(e2, q) * inv > 0;
}

}  // namespace

Status ParseLuminaireSchedule(const std::string& text, const std::string& name,
                              const std::string& base_dir, LuminaireSchedule* out) {
  out->path = name;
  out->luminaires.clear();
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    return Status::InvalidArgument(name + ": not a JSON luminaire schedule (docs/luminaires.md)");
  }
  if (!j.is_object() || !j.contains("luminaires") || !j["luminaires"].is_array()) {
    return Status::InvalidArgument(name + ": needs a \"luminaires\" array (docs/luminaires.md)");
  }
  size_t index = 0;
  for (const nlohmann::json& e : j["luminaires"]) {
    Luminaire l;
    if (e.is_object() && e.contains("name") && e["name"].is_string()) {
      l.name = e["name"].get<std::string>();
    } else {
      l.name = "#";  // (not "#" + std::to_string(...), which trips GCC 12's -Wrestrict)
      l.name += std::to_string(index);
    }
    ++index;
    auto bad = [&](const std::string& what) {
      return Status::InvalidArgument(name + ": luminaire '" + l.name + "': " + what);
    };
    if (!e.is_object()) return bad("is not an object");
    for (auto it = e.begin(); it != e.end(); ++it) {
      static const char* kKeys[] = {"name", "position", "aim", "c0", "lumens", "ies", "cct"};
      bool known = false;
      for (const char* k : kKeys) known |= it.key() == k;
      if (!known) return bad("unknown key \"" + it.key() + "\"");
    }
    double p[3];
    if (!e.contains("position") || !Vec3Of(e["position"], p)) {
      return bad("needs \"position\": [x, y, z] in metres");
    }
    l.position = {p[0], p[1], p[2]};
    double aim[3] = {0, 0, -1};
    if (e.contains("aim") && !Vec3Of(e["aim"], aim)) return bad("\"aim\" must be [x, y, z]");
    const double alen = std::sqrt(Dot3(aim, aim));
    if (!(alen > 1e-9)) return bad("\"aim\" is zero");
    for (double& a : aim) a /= alen;
    double c0[3] = {1, 0, 0};
    if (std::abs(aim[0]) > 0.9) c0[0] = 0, c0[1] = 1;
    if (e.contains("c0") && !Vec3Of(e["c0"], c0)) return bad("\"c0\" must be [x, y, z]");
    const double along = Dot3(c0, aim);
    for (int i = 0; i < 3; ++i) c0[i] -= along * aim[i];
    const double clen = std::sqrt(Dot3(c0, c0));
    if (!(clen > 1e-6)) return bad("\"c0\" is parallel to the aim");
    for (double& c : c0) c /= clen;
    l.aim = {float(aim[0]), float(aim[1]), float(aim[2])};
    l.c0 = {float(c0[0]), float(c0[1]), float(c0[2])};
    // Rounded to float, made unit and perpendicular again to float precision.
    l.aim = Normalize(l.aim);
    l.c0 = Normalize(l.c0 - l.aim * Dot(l.c0, l.aim));
    if (e.contains("cct")) {
      if (!e["cct"].is_number()) return bad("\"cct\" must be a number of kelvin");
      l.cct = e["cct"].get<double>();
      if (!(l.cct >= kMinCct && l.cct <= kMaxCct)) {
        return bad("\"cct\" " + Num(l.cct) + " K is outside 1667 to 25000 K");
      }
    }
    const bool has_lumens = e.contains("lumens");
    if (has_lumens) {
      if (!e["lumens"].is_number()) return bad("\"lumens\" must be a number");
      l.lumens = e["lumens"].get<double>();
      if (!(l.lumens > 0 && std::isfinite(l.lumens))) return bad("\"lumens\" must be > 0");
    }
    if (e.contains("ies")) {
      if (!e["ies"].is_string() || e["ies"].get<std::string>().empty()) {
        return bad("\"ies\" must be a file name");
      }
      std::string path = e["ies"].get<std::string>();
      if (path[0] != '/' && !base_dir.empty()) path = base_dir + "/" + path;
      IesPhotometry ies;
      Status s = ReadIesFile(path, &ies);
      if (!s.ok()) return bad(s.message());
      l.ies = path;
      l.table = ies.table;
      if (!has_lumens) l.lumens = ies.table->total();
    } else if (has_lumens) {
      l.table = CosineTable();
    } else {
      return bad("needs \"lumens\" or \"ies\"");
    }
    out->luminaires.push_back(std::move(l));
  }
  if (out->luminaires.empty()) return Status::InvalidArgument(name + ": lists no luminaire");
  return Status::OK();
}

Status ReadLuminaireSchedule(const std::string& path, LuminaireSchedule* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::IOError(path + ": cannot read the luminaire schedule");
  std::ostringstream ss;
  ss << f.rdbuf();
  const size_t slash = path.rfind('/');
  return ParseLuminaireSchedule(ss.str(), path,
                                slash == std::string::npos ? "" : path.substr(0, slash), out);
}

Light LuminaireLight(const Luminaire& l, Vec3d room_origin, uint32_t id) {
  Light light;
  light.id = id;
  light.kind = LightKind::kGoniometric;
  light.position = (l.position - room_origin).ToFloat();
  light.edge_u = l.c0;
  light.edge_v = l.aim;
  light.power = BlackBodyRgb(l.cct) * float(l.lumens / kLumensPerWatt);
  light.intensity = l.table;
  return light;
}

bool RoomContainsPoint(const Room& room, Vec3d p) {
  if (room.vertices.empty()) return false;
  Vec3d lo(room.vertices[0]), hi = lo;
  for (const Vec3f& v : room.vertices) lo = Min(lo, Vec3d(v)), hi = Max(hi, Vec3d(v));
  const Vec3d local = p - room.origin;
  if (local.x < lo.x || local.y < lo.y || local.z < lo.z || local.x > hi.x || local.y > hi.y ||
      local.z > hi.z) {
    return false;
  }
  // Three directions of no special alignment, mostly upward: from a ceiling luminaire they meet
  // the ceiling rather than the furniture below it (which need not be closed).
  static const double kDirs[3][3] = {{0.1913, 0.2591, 0.9467},
                                     {-0.3187, 0.1409, 0.9373},
                                     {0.1571, -0.3383, 0.9278}};
  int inside = 0;
  for (const auto& d : kDirs) {
    int crossings = 0;
    for (const Triangle& t : room.triangles) {
      crossings += Crosses(local, d, Vec3d(room.vertices[t.v[0]]), Vec3d(room.vertices[t.v[1]]),
                           Vec3d(room.vertices[t.v[2]]))
                       ? 1
                       : 0;
    }
    inside += crossings % 2;
  }
  return inside >= 2;
}

std::vector<size_t> LuminairesInRoom(const LuminaireSchedule& schedule, const Room& room,
                                     std::vector<bool>* placed) {
  std::vector<size_t> in;
  for (size_t i = 0; i < schedule.luminaires.size(); ++i) {
    if ((*placed)[i] || !RoomContainsPoint(room, schedule.luminaires[i].position)) continue;
    (*placed)[i] = true;
    in.push_back(i);
  }
  return in;
}

Status UnplacedLuminaireError(const LuminaireSchedule& schedule, const std::vector<bool>& placed) {
  for (size_t i = 0; i < schedule.luminaires.size(); ++i) {
    if (placed[i]) continue;
    const Luminaire& l = schedule.luminaires[i];
    return Status::InvalidArgument(schedule.path + ": luminaire '" + l.name + "' at (" +
                                   Num(l.position.x) + ", " + Num(l.position.y) + ", " +
                                   Num(l.position.z) + ") lies in no room");
  }
  return Status::OK();
}

Status PlaceLuminaires(BuildingDb* db, const LuminaireSchedule& schedule, bool keep_existing,
                       LuminairePlacement* out) {
  *out = LuminairePlacement();
  BuildingMeta meta;
  std::vector<std::vector<size_t>> in_room;
  {
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db->env().BeginRead(&txn));
    CELLAR_RETURN_IF_ERROR(ReadBuildingMeta(txn, db->tables(), &meta));
    TraceConfig config;
    if (ReadTraceConfig(txn, db->tables(), &config).ok()) {
      return Status::InvalidArgument(db->path() +
                                     ": already traced; luminaires are placed before a trace");
    }
    std::vector<bool> placed(schedule.luminaires.size(), false);
    in_room.resize(meta.room_count);
    for (uint32_t id = 0; id < meta.room_count; ++id) {
      Room room;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db->tables(), id, &room));
      in_room[id] = LuminairesInRoom(schedule, room, &placed);
    }
    CELLAR_RETURN_IF_ERROR(UnplacedLuminaireError(schedule, placed));
  }
  uint32_t next_light = 0;
  uint64_t raw_delta = 0, stored_delta = 0;  // modulo 2^64: old bytes out, new bytes in
  bool numbers_moved = false;  // some room before has a different light count than it had
  const uint32_t kRoomsPerTransaction = 64;
  for (uint32_t first = 0; first < meta.room_count; first += kRoomsPerTransaction) {
    const uint32_t end = std::min(meta.room_count, first + kRoomsPerTransaction);
    // Update may run the body again (a full map): it starts from the counts before it, and they
    // move on only once it committed.
    uint32_t light = 0, rewritten = 0;
    uint64_t raw = 0, stored = 0;
    bool moved = false;
    CELLAR_RETURN_IF_ERROR(db->env().Update([&](WriteTransaction& txn) {
      light = next_light, rewritten = 0, raw = raw_delta, stored = stored_delta;
      moved = numbers_moved;
      for (uint32_t id = first; id < end; ++id) {
        // A room without luminaires whose lights keep their numbers (none removed or added
        // before it, or none to renumber) is left as it is, its geometry not even decoded.
        if (in_room[id].empty()) {
          RoomFacts facts;
          Status fs = ReadRoomFacts(txn, db->tables(), id, &facts);
          if (!fs.ok() && !fs.IsNotFound()) return fs;
          if (fs.ok() && facts.lights == 0) continue;
          if (fs.ok() && keep_existing && !moved) {
            light += facts.lights;
            continue;
          }
        }
        Room room;
        CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db->tables(), id, &room));
        std::vector<Light> lights;
        if (keep_existing) lights = room.lights;
        for (size_t i : in_room[id]) {
          lights.push_back(LuminaireLight(schedule.luminaires[i], room.origin, 0));
        }
        // Unchanged: no luminaire here, and the lights kept already have their new numbers.
        bool same = in_room[id].empty() && lights.size() == room.lights.size();
        for (size_t i = 0; i < lights.size(); ++i) {
          same &= lights[i].id == light + uint32_t(i);
          lights[i].id = light + uint32_t(i);
        }
        light += uint32_t(lights.size());
        if (same) continue;
        moved |= lights.size() != room.lights.size();  // the later rooms' numbers move
        FramedRoom before;
        FrameRoom(room, &before);
        room.lights = std::move(lights);
        CELLAR_RETURN_IF_ERROR(room.Validate());
        uint64_t new_raw = 0, new_stored = 0;
        CELLAR_RETURN_IF_ERROR(WriteRoom(txn, db->tables(), room, &new_raw, &new_stored));
        raw += new_raw - before.raw_bytes;
        stored += new_stored - before.stored_bytes;
        ++rewritten;
      }
      if (end < meta.room_count) return Status::OK();
      BuildingMeta m = meta;
      m.light_count = light;
      m.uncompressed_room_bytes += raw;
      m.compressed_room_bytes += stored;
      nlohmann::json params = nlohmann::json::parse(m.generator_params, nullptr, false);
      if (!params.is_object()) params = nlohmann::json::object();
      params["luminaires"] = {{"schedule", schedule.path},
                              {"count", schedule.luminaires.size()},
                              {"kept_lights", keep_existing}};
      m.generator_params = params.dump();
      return WriteBuildingMeta(txn, db->tables(), m);
    }));
    next_light = light, raw_delta = raw, stored_delta = stored, numbers_moved = moved;
    out->rooms_rewritten += rewritten;
  }
  out->luminaires = uint32_t(schedule.luminaires.size());
  out->lights = next_light;
  for (const Luminaire& l : schedule.luminaires) out->lumens += l.lumens;
  return Status::OK();
}

}  // namespace cellar
