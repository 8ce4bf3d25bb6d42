#include "modeler/obj_export.h"

#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>
#include <vector>

#include "engine/output_file.h"

namespace cellar {
namespace {

// An OutputFile written with printf: the stream keeps the first write error, reported by Finish.
class TextFile {
 public:
  explicit TextFile(std::string path) : path_(std::move(path)) {}
  Status Open() { return file_.Open(path_); }
  void Printf(const char* format, ...) __attribute__((format(printf, 2, 3))) {
    va_list args;
    va_start(args, format);
    std::vfprintf(file_.stream(), format, args);
    va_end(args);
  }
  Status Finish() { return file_.Finish(); }
  Status Commit() { return file_.Commit(); }

 private:
  std::string path_;
  OutputFile file_;
};

// Room and material names as OBJ identifiers: no white space.
std::string Identifier(const std::string& name) {
  std::string s = name.empty() ? std::string("unnamed") : name;
  for (char& c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) c = '_';
  }
  return s;
}

// Materials written so far, by their value; the same value under the same name is written once.
class MaterialTable {
 public:
  // The MTL name of `m` of room `room`, writing its newmtl entry when it is new.
  std::string NameOf(const Material& m, uint32_t room, TextFile& mtl) {
    const Key key{m.name,     uint8_t(m.kind), m.albedo.x,   m.albedo.y,
                  m.albedo.z, m.emission.x,    m.emission.y, m.emission.z};
    auto it = names_.find(key);
    if (it != names_.end()) return it->second;
    std::string name = Identifier(m.name);
    if (used_.count(name))
      name += "_room" + std::to_string(room) + "_" + std::to_string(used_.size());
    used_.insert(name);
    names_.emplace(key, name);
    mtl.Printf("newmtl %s\n", name.c_str());
    if (m.kind == MaterialKind::kMirror) {
      mtl.Printf("Kd 0 0 0\nKs %.6g %.6g %.6g\nillum 3\n", m.albedo.x, m.albedo.y, m.albedo.z);
    } else {
      mtl.Printf("Kd %.6g %.6g %.6g\nillum 1\n", m.albedo.x, m.albedo.y, m.albedo.z);
    }
    if (m.emission.x > 0 || m.emission.y > 0 || m.emission.z > 0) {
      mtl.Printf("Ke %.6g %.6g %.6g\n", m.emission.x, m.emission.y, m.emission.z);
    }
    mtl.Printf("\n");
    return name;
  }

 private:
  using Key = std::tuple<std::string, uint8_t, float, float, float, float, float, float>;
  std::map<Key, std::string> names_;
  std::set<std::string> used_;
};

const char* LightKindName(LightKind k) {
  return k == LightKind::kRect ? "rect" : k == LightKind::kGoniometric ? "goniometric" : "point";
}

Status WriteRoomObj(const Room& r, TextFile& obj, TextFile& mtl, MaterialTable& materials,
                    uint64_t* next_vertex, ObjExportSummary* sum) {
  const std::string group = "room_" + std::to_string(r.id) + "_" + Identifier(r.name);
  obj.Printf("\n# room %u '%s' floor %u origin %.6f %.6f %.6f\n", r.id, r.name.c_str(), r.floor,
             r.origin.x, r.origin.y, r.origin.z);
  for (const Light& l : r.lights) {
    const Vec3d p = r.origin + Vec3d(l.position);
    obj.Printf("# light %u %s position %.6f %.6f %.6f power %.6g %.6g %.6g W", l.id,
               LightKindName(l.kind), p.x, p.y, p.z, l.power.x, l.power.y, l.power.z);
    if (l.kind == LightKind::kRect) {
      obj.Printf(" edge_u %.6g %.6g %.6g edge_v %.6g %.6g %.6g", l.edge_u.x, l.edge_u.y, l.edge_u.z,
                 l.edge_v.x, l.edge_v.y, l.edge_v.z);
    }
    if (l.kind == LightKind::kGoniometric) {
      obj.Printf(" aim %.6g %.6g %.6g c0 %.6g %.6g %.6g", l.edge_v.x, l.edge_v.y, l.edge_v.z,
                 l.edge_u.x, l.edge_u.y, l.edge_u.z);
    }
    obj.Printf("\n");
    ++sum->lights;
  }
  for (const Vec3f& v : r.vertices) {
    const Vec3d p = r.origin + Vec3d(v);
    obj.Printf("v %.6f %.6f %.6f\n", p.x, p.y, p.z);
  }
  const uint64_t base = *next_vertex;
  auto face = [&](const Triangle& t) {
    obj.Printf("f %llu %llu %llu\n", (unsigned long long)(base + t.v[0]),
               (unsigned long long)(base + t.v[1]), (unsigned long long)(base + t.v[2]));
  };
  obj.Printf("g %s\n", group.c_str());
  int current = -1;
  for (size_t i = 0; i < r.triangles.size(); ++i) {
    const uint16_t m = r.triangle_material[i];
    if (m == kPortalMaterial) continue;
    if (int(m) != current) {
      obj.Printf("usemtl %s\n", materials.NameOf(r.materials[m], r.id, mtl).c_str());
      current = m;
    }
    face(r.triangles[i]);
    ++sum->triangles;
  }
  for (const Portal& p : r.portals) {
    obj.Printf("g portal_%u_to_%u\nusemtl cellar_portal\n", r.id, p.neighbour);
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
      face(r.triangles[t]);
      ++sum->portal_triangles;
    }
  }
  *next_vertex += r.vertices.size();
  ++sum->rooms;
  return Status::OK();
}

}  // namespace

Status ExportObj(BuildingDb& db, const std::string& obj_path, std::optional<uint32_t> room,
                 ObjExportSummary* summary) {
  ObjExportSummary sum;
  const std::filesystem::path mtl_path = std::filesystem::path(obj_path).replace_extension(".mtl");
  TextFile obj(obj_path), mtl(mtl_path.string());

  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  // Look the room up before creating any file, so a wrong room number leaves nothing behind.
  Room one;
  if (room) CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db.tables(), *room, &one));
  // The meta read now, not db.meta(): that one is empty for a database generated by this process.
  BuildingMeta meta;
  Status s = ReadBuildingMeta(txn, db.tables(), &meta);
  if (!s.ok() && !s.IsNotFound()) return s;

  if (mtl_path == std::filesystem::path(obj_path)) {
    return Status::InvalidArgument(obj_path + ": the OBJ file and its MTL file would be one file");
  }
  CELLAR_RETURN_IF_ERROR(obj.Open());
  CELLAR_RETURN_IF_ERROR(mtl.Open());
  obj.Printf("# Cellar building '%s' (%s) exported from %s\n", meta.generator.c_str(),
             meta.generator_params.c_str(), db.path().c_str());
  obj.Printf("# units: metres, z up; world coordinates\nmtllib %s\n",
             mtl_path.filename().string().c_str());
  mtl.Printf("# Cellar materials\n\nnewmtl cellar_portal\nKd 0.2 0.8 0.2\nd 0.3\nillum 1\n\n");
  MaterialTable materials;
  uint64_t next_vertex = 1;  // OBJ indices start at 1
  if (room) {
    CELLAR_RETURN_IF_ERROR(WriteRoomObj(one, obj, mtl, materials, &next_vertex, &sum));
  } else {
    std::vector<uint32_t> ids;
    CELLAR_RETURN_IF_ERROR(ListRooms(txn, db.tables(), &ids));
    for (uint32_t id : ids) {
      Room r;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db.tables(), id, &r));
      CELLAR_RETURN_IF_ERROR(WriteRoomObj(r, obj, mtl, materials, &next_vertex, &sum));
    }
  }
  // Both written out before either replaces its destination.
  CELLAR_RETURN_IF_ERROR(obj.Finish());
  CELLAR_RETURN_IF_ERROR(mtl.Finish());
  CELLAR_RETURN_IF_ERROR(obj.Commit());
  CELLAR_RETURN_IF_ERROR(mtl.Commit());
  if (summary) *summary = sum;
  return Status::OK();
}

}  // namespace cellar
