#include "modeler/import_model.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "modeler/building_writer.h"
#include "modeler/find_rooms.h"
#include "modeler/ifc_reader.h"
#include "modeler/room_builder.h"
#include "nlohmann/json.hpp"

namespace cellar {
namespace {

double Dot(Vec3d a, Vec3d b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3d Scale(Vec3d v, double s) { return {v.x * s, v.y * s, v.z * s}; }
Vec3d Cross(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double Length(Vec3d v) { return std::sqrt(Dot(v, v)); }
Vec3d Normal(const Vec3d p[3]) {
  const Vec3d n = Cross(p[1] - p[0], p[2] - p[0]);
  const double l = Length(n);
  return l > 0 ? Scale(n, 1 / l) : Vec3d();
}
std::string Where(Vec3d p) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.2f, %.2f, %.2f)", p.x, p.y, p.z);
  return b;
}

// A triangle of the model in world coordinates (metres, z up) with an index into the material
// table; `to` says what a shell triangle is: kSurface, or the plan index of the room a portal
// triangle leads to.
constexpr int64_t kSurface = -1;
struct Tri {
  Vec3d p[3];
  uint32_t material = 0;
  int64_t to = kSurface;
};

// The triangles of one named node of the model (with its unnamed descendants).
struct Piece {
  std::string name;       // the node's name
  std::string kind;       // IFC class ("IfcSpace", ...), "room", "portal", "window", or ""
  std::string label;      // the IFC entity's Name, or what follows "room:" etc.
  int storey = -1;        // index of the IfcBuildingStorey above it
  std::string export_id;  // a room group of `cellar export`: its room id there
  std::vector<Tri> tris;
  Vec3d lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  void Grow(Vec3d p) {
    lo = Min(lo, p);
    hi = Max(hi, p);
  }
  Vec3d Centre() const { return Scale(lo + hi, 0.5); }
};

bool StartsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// "IfcSpace_A102_0BTBFw6f90Nfh9rP1dlXr2" (Assimp's IFC node name: class, Name, GlobalId) ->
// ("IfcSpace", "A102").
void SplitIfcName(const std::string& node, std::string* kind, std::string* label) {
  const size_t a = node.find('_');
  *kind = node.substr(0, a);
  std::string rest = a == std::string::npos ? "" : node.substr(a + 1);
  // The GlobalId is 22 characters of IFC's base 64, '_' and '$' among them.
  if (rest.size() > 23 && rest[rest.size() - 23] == '_') rest.resize(rest.size() - 23);
  *label = rest;
}

// `cellar export --obj` names its groups room_<id>_<name> and portal_<id>_to_<id> (the portal's
// triangles once in each of its rooms): read back as rooms and one-sided portals.
bool ExportGroup(const std::string& name, std::string* kind, std::string* label) {
  unsigned a = 0, b = 0;
  int used = 0;
  if (std::sscanf(name.c_str(), "portal_%u_to_%u%n", &a, &b, &used) == 2 &&
      size_t(used) == name.size()) {
    *kind = "exported portal";
    *label = std::to_string(a) + ":" + std::to_string(b);
    return true;
  }
  if (std::sscanf(name.c_str(), "room_%u_%n", &a, &used) == 1 && used > 0) {
    *kind = "exported room";
    *label = std::to_string(a);
    return true;
  }
  return false;
}

bool Significant(const std::string& name) {
  if (StartsWith(name, "room:") || StartsWith(name, "portal:") || StartsWith(name, "window:")) {
    return true;
  }
  std::string kind, label;
  if (ExportGroup(name, &kind, &label)) return true;
  return StartsWith(name, "Ifc") && !StartsWith(name, "IfcMappedItem");
}

struct Model {
  std::vector<Material> materials;  // the model's, then the shell faces' and the window's
  std::map<std::string, uint32_t> material_of_name;
  std::vector<Piece> pieces;
  std::vector<std::string> storeys;
  bool ifc = false;
  std::string reader = "Assimp";  // or "IFC++"
  // IfcOpeningElements that IFC++ subtracted from their walls (Assimp's come as empty pieces).
  uint64_t subtracted_openings = 0;
  std::vector<std::string> problems;  // what the reader could not read or build
};

struct Flattener {
  const aiScene* scene;
  bool z_up;
  Model* model;

  Vec3d World(const aiMatrix4x4& m, const aiVector3D& v) const {
    const aiVector3D w = m * v;
    if (z_up) return {w.x, w.y, w.z};
    return {w.x, -double(w.z), w.y};  // y up -> z up, a rotation about x
  }

  void Walk(const aiNode* node, const aiMatrix4x4& parent, int piece, int storey) {
    const aiMatrix4x4 m = parent * node->mTransformation;
    const std::string name = node->mName.C_Str();
    if (StartsWith(name, "IfcBuildingStorey")) {
      std::string kind, label;
      SplitIfcName(name, &kind, &label);
      storey = int(model->storeys.size());
      model->storeys.push_back(label);
    }
    if (Significant(name) || (piece < 0 && node->mNumMeshes > 0)) {
      Piece p;
      p.name = name;
      p.storey = storey;
      if (StartsWith(name, "Ifc")) {
        SplitIfcName(name, &p.kind, &p.label);
      } else if (ExportGroup(name, &p.kind, &p.label)) {
        if (p.kind == "exported room") {
          p.kind = "room";
          p.export_id = p.label;
          p.label = name.substr(name.find('_', 5) + 1);  // the name after room_<id>_
        }
      } else {
        const size_t colon = name.find(':');
        if (colon != std::string::npos && Significant(name)) {
          p.kind = name.substr(0, colon);
          p.label = name.substr(colon + 1);
        } else {
          p.label = name;
        }
      }
      piece = int(model->pieces.size());
      model->pieces.push_back(std::move(p));
    }
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[i]];
      Piece& p = model->pieces[size_t(piece)];
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines
        Tri t;
        for (int k = 0; k < 3; ++k) {
          t.p[k] = World(m, mesh->mVertices[face.mIndices[k]]);
          p.Grow(t.p[k]);
        }
        t.material = mesh->mMaterialIndex;
        p.tris.push_back(t);
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) Walk(node->mChildren[c], m, piece, storey);
  }
};

// The products IFC++ read, as the pieces Assimp's nodes give (class, Name, storey, triangles).
Status ReadModelWithIfcPlusPlus(const std::string& file, Model* model) {
  IfcModelTriangles ifc;
  CELLAR_RETURN_IF_ERROR(ReadIfcProducts(file, &ifc));
  model->reader = "IFC++";
  for (const IfcSurfaceColour& c : ifc.colours) {
    Material m;
    m.name = c.name;
    // Albedos must stay below 1 for the tracer's Russian roulette to end paths.
    m.albedo = {std::clamp(c.diffuse.x, 0.0f, 0.95f), std::clamp(c.diffuse.y, 0.0f, 0.95f),
                std::clamp(c.diffuse.z, 0.0f, 0.95f)};
    model->material_of_name.emplace(m.name, uint32_t(model->materials.size()));
    model->materials.push_back(m);
  }
  model->storeys = ifc.storeys;
  for (IfcProductTriangles& product : ifc.products) {
    Piece p;
    p.name = product.ifc_class + "_" + product.name;
    p.kind = product.ifc_class;
    p.label = product.name;
    p.storey = product.storey;
    p.tris.resize(product.triangles.size());
    for (size_t i = 0; i < product.triangles.size(); ++i) {
      Tri& t = p.tris[i];
      for (int k = 0; k < 3; ++k) {
        t.p[k] = product.triangles[i][size_t(k)];
        p.Grow(t.p[k]);
      }
      t.material = product.colour[i];
    }
    std::vector<std::array<Vec3d, 3>>().swap(product.triangles);
    model->ifc |= p.kind == "IfcSpace";
    model->pieces.push_back(std::move(p));
  }
  model->subtracted_openings = ifc.opening_elements;
  model->problems = std::move(ifc.problems);
  return Status::OK();
}

// Whether `file` goes through IFC++: an IFC (STEP) file of a schema other than IFC 2x3, or of
// any schema when `choice` is "ifcplusplus".
bool ReadsWithIfcPlusPlus(const std::string& file, const std::string& choice) {
  const std::string schema = StepFileSchema(file);
  if (schema.rfind("IFC", 0) != 0) return false;  // not IFC: Assimp reads the rest
  return choice == "ifcplusplus" || schema.rfind("IFC2X3", 0) != 0;  // IFC2X3, IFC2X3_TC1
}

Status ReadModel(const std::string& file, const ImportOptions& options, Model* model) {
  std::ifstream probe(file, std::ios::binary);
  if (!probe) return Status::InvalidArgument(file + ": cannot read: " + std::strerror(errno));
  if (ReadsWithIfcPlusPlus(file, options.ifc_reader)) return ReadModelWithIfcPlusPlus(file, model);
  const bool z_up = options.z_up;
  Assimp::Importer importer;
  // The spaces' own solids are the rooms.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_IFC_SKIP_SPACE_REPRESENTATIONS, false);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      file, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    std::string why = importer.GetErrorString();
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    std::replace(why.begin(), why.end(), '\n', ' ');
    return Status::InvalidArgument(file + ": not a model Cellar can read (" + why + ")");
  }
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    aiString name;
    scene->mMaterials[i]->Get(AI_MATKEY_NAME, name);
    aiColor3D c(0.6f, 0.6f, 0.6f);
    scene->mMaterials[i]->Get(AI_MATKEY_COLOR_DIFFUSE, c);
    Material m;
    m.name = name.length > 0 ? name.C_Str() : "material " + std::to_string(i);
    // Albedos must stay below 1 for the tracer's Russian roulette to end paths.
    m.albedo = {std::clamp(c.r, 0.0f, 0.95f), std::clamp(c.g, 0.0f, 0.95f),
                std::clamp(c.b, 0.0f, 0.95f)};
    model->material_of_name.emplace(m.name, uint32_t(model->materials.size()));
    model->materials.push_back(m);
  }
  if (model->materials.empty()) {
    Material m;
    m.name = "default";
    model->materials.push_back(m);
  }
  Flattener f{scene, z_up, model};
  f.Walk(scene->mRootNode, aiMatrix4x4(), -1, -1);
  for (const Piece& p : model->pieces) model->ifc |= p.kind == "IfcSpace" && !p.tris.empty();
  return Status::OK();
}

// The shell faces' and the openings' materials, after the model's.
struct ShellMaterials {
  uint32_t floor, wall, ceiling, window;
};

ShellMaterials AddShellMaterials(Model* model) {
  auto add = [&](const char* name, float albedo, MaterialKind kind) {
    Material m;
    m.name = name;
    m.kind = kind;
    m.albedo = {albedo, albedo, albedo};
    model->material_of_name[name] = uint32_t(model->materials.size());
    model->materials.push_back(m);
    return uint32_t(model->materials.size() - 1);
  };
  ShellMaterials s;
  s.floor = add("floor", 0.3f, MaterialKind::kDiffuse);
  s.wall = add("wall", 0.6f, MaterialKind::kDiffuse);
  s.ceiling = add("ceiling", 0.8f, MaterialKind::kDiffuse);
  s.window = add("window", 0.0f, MaterialKind::kOutside);
  return s;
}

// Applies `--materials FILE`: each line `NAME = diffuse R G B | mirror R G B | outside`.
Status ApplyMaterialsFile(const std::string& path, Model* model) {
  std::ifstream in(path);
  if (!in) return Status::InvalidArgument(path + ": cannot read: " + std::strerror(errno));
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string at = path + ":" + std::to_string(n) + ": ";
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const size_t eq = line.find('=');
    if (eq == std::string::npos) {
      return Status::InvalidArgument(at +
                                     "expected `NAME = diffuse R G B`, `NAME = mirror R G B` "
                                     "or `NAME = outside`");
    }
    auto trim = [](std::string s) {
      s.erase(0, s.find_first_not_of(" \t\r"));
      s.erase(s.find_last_not_of(" \t\r") + 1);
      return s;
    };
    const std::string name = trim(line.substr(0, eq));
    std::istringstream words(line.substr(eq + 1));
    std::string kind;
    words >> kind;
    Material m;
    m.name = name;
    if (kind == "outside") {
      m.kind = MaterialKind::kOutside;
      m.albedo = {0, 0, 0};
    } else if (kind == "diffuse" || kind == "mirror") {
      m.kind = kind == "mirror" ? MaterialKind::kMirror : MaterialKind::kDiffuse;
      float c[3];
      for (float& v : c) {
        if (!(words >> v) || !(v >= 0 && v < 1)) {
          return Status::InvalidArgument(at + name + ": " + kind +
                                         " takes three reflectances in [0, 1)");
        }
      }
      m.albedo = {c[0], c[1], c[2]};
    } else {
      return Status::InvalidArgument(at + name + ": unknown kind '" + kind +
                                     "' (diffuse, mirror or outside)");
    }
    std::string extra;
    if (words >> extra) return Status::InvalidArgument(at + name + ": unexpected '" + extra + "'");
    bool found = false;
    auto it = model->material_of_name.find(name);
    if (it != model->material_of_name.end()) {
      model->materials[it->second].kind = m.kind;
      model->materials[it->second].albedo = m.albedo;
      found = true;
    }
    // A node's name: its triangles take the material.
    uint32_t index = UINT32_MAX;
    for (Piece& p : model->pieces) {
      if (p.name != name && p.label != name) continue;
      if (index == UINT32_MAX) {
        index = uint32_t(model->materials.size());
        m.name = "object " + name;
        model->materials.push_back(m);
      }
      for (Tri& t : p.tris) t.material = index;
      found = true;
    }
    if (!found) {
      return Status::InvalidArgument(at + "'" + name +
                                     "' names no material, object or shell face of the model");
    }
  }
  return Status::OK();
}

// ---------------------------------------------------------------------------------------------
// Room shells

struct RoomPlan {
  std::string name;
  int storey = -1;
  uint32_t floor = 0;
  std::vector<Tri> shell;  // facing into the room; portals and windows included
  Vec3d lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  bool kept = true;
  uint32_t id = 0;
  std::vector<size_t> furniture;  // pieces
  // Found rooms: their furniture triangles (from any piece) and how many pieces they come from;
  // their shells have no T-junction to split.
  std::vector<Tri> loose_furniture;
  uint64_t loose_pieces = 0;
  bool found = false;
};

// Vertices closer than a micrometre are one vertex (Assimp joins identical ones exactly; cut
// walls compute theirs).
struct Key {
  int64_t x, y, z;
  bool operator<(const Key& o) const { return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z); }
  bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
};
Key KeyOf(Vec3d p) {
  return {std::llround(p.x * 1e6), std::llround(p.y * 1e6), std::llround(p.z * 1e6)};
}

// Turns the triangles to face into the volume they bound: first each connected piece made
// consistent (a triangle turned to run each shared edge against its neighbour, as models often
// mix windings), then each piece turned by the sign of the volume it encloses.
void FaceInward(std::vector<Tri>* tris) {
  std::map<std::pair<Key, Key>, std::vector<size_t>> by_edge;
  for (size_t i = 0; i < tris->size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      Key a = KeyOf((*tris)[i].p[k]), b = KeyOf((*tris)[i].p[(k + 1) % 3]);
      if (b < a) std::swap(a, b);
      by_edge[{a, b}].push_back(i);
    }
  }
  // Whether triangle t runs from a to b.
  auto runs = [&](size_t t, const Key& a, const Key& b) {
    for (int k = 0; k < 3; ++k) {
      if (KeyOf((*tris)[t].p[k]) == a && KeyOf((*tris)[t].p[(k + 1) % 3]) == b) return true;
    }
    return false;
  };
  std::vector<int> piece(tris->size(), -1);
  int pieces = 0;
  for (size_t seed = 0; seed < tris->size(); ++seed) {
    if (piece[seed] >= 0) continue;
    std::vector<size_t> stack = {seed}, members;
    piece[seed] = pieces;
    while (!stack.empty()) {
      const size_t t = stack.back();
      stack.pop_back();
      members.push_back(t);
      for (int k = 0; k < 3; ++k) {
        const Key a = KeyOf((*tris)[t].p[k]), b = KeyOf((*tris)[t].p[(k + 1) % 3]);
        const auto& list = by_edge[a < b ? std::pair{a, b} : std::pair{b, a}];
        if (list.size() != 2) continue;  // open or shared by more: no rule to follow
        const size_t n = list[0] == t ? list[1] : list[0];
        if (piece[n] >= 0) continue;
        if (runs(n, a, b)) std::swap((*tris)[n].p[1], (*tris)[n].p[2]);
        piece[n] = pieces;
        stack.push_back(n);
      }
    }
    double volume = 0;
    for (size_t t : members) {
      const Tri& x = (*tris)[t];
      volume += Dot(x.p[0], Cross(x.p[1], x.p[2]));
    }
    if (volume > 0) {
      for (size_t t : members) std::swap((*tris)[t].p[1], (*tris)[t].p[2]);
    }
    ++pieces;
  }
}

using Edge = std::pair<Key, Key>;
Edge EdgeOf(Vec3d a, Vec3d b) {
  Key ka = KeyOf(a), kb = KeyOf(b);
  if (kb < ka) std::swap(ka, kb);
  return {ka, kb};
}

std::map<Edge, int> EdgeUses(const std::vector<Tri>& tris) {
  std::map<Edge, int> uses;
  for (const Tri& t : tris) {
    for (int k = 0; k < 3; ++k) uses[EdgeOf(t.p[k], t.p[(k + 1) % 3])]++;
  }
  return uses;
}

// Moves every vertex within 10 micrometres of one seen before onto it: the corners a cut wall
// computes from another space's figures (a hole's edge at z = 0.0190004 against the floor's
// 0.0190009) become the shell's own.
void WeldVertices(std::vector<Tri>* tris) {
  constexpr double kCell = 1e-4, kWeld2 = 1e-5 * 1e-5;
  std::map<Key, std::vector<Vec3d>> cells;
  auto cell = [&](Vec3d p) {
    return Key{int64_t(std::floor(p.x / kCell)), int64_t(std::floor(p.y / kCell)),
               int64_t(std::floor(p.z / kCell))};
  };
  for (Tri& t : *tris) {
    for (Vec3d& p : t.p) {
      const Key c = cell(p);
      bool moved = false;
      for (int64_t dx = -1; dx <= 1 && !moved; ++dx) {
        for (int64_t dy = -1; dy <= 1 && !moved; ++dy) {
          for (int64_t dz = -1; dz <= 1 && !moved; ++dz) {
            auto it = cells.find(Key{c.x + dx, c.y + dy, c.z + dz});
            if (it == cells.end()) continue;
            for (const Vec3d& q : it->second) {
              const Vec3d d = q - p;
              if (Dot(d, d) <= kWeld2) {
                p = q;
                moved = true;
                break;
              }
            }
          }
        }
      }
      if (!moved) cells[c].push_back(p);
    }
  }
}

// Splits triangles at vertices of other triangles that lie inside one of their edges (the
// T-junctions a cut wall leaves on the floor's and ceiling's edges), so that every edge is shared
// whole.
void SplitTJunctions(std::vector<Tri>* tris) {
  for (int pass = 0; pass < 16; ++pass) {
    std::map<Key, Vec3d> points;
    for (const Tri& t : *tris) {
      for (const Vec3d& p : t.p) points.emplace(KeyOf(p), p);
    }
    const std::map<Edge, int> uses = EdgeUses(*tris);
    bool split = false;
    std::vector<Tri> out;
    out.reserve(tris->size());
    for (const Tri& t : *tris) {
      bool done = false;
      for (int k = 0; k < 3 && !done; ++k) {
        const Vec3d a = t.p[k], b = t.p[(k + 1) % 3], c = t.p[(k + 2) % 3];
        if (uses.at(EdgeOf(a, b)) != 1) continue;
        const Vec3d ab = b - a;
        const double len2 = Dot(ab, ab);
        for (const auto& [key, v] : points) {
          const double s = Dot(v - a, ab) / len2;
          if (s <= 1e-9 || s >= 1 - 1e-9) continue;
          const Vec3d off = v - (a + Scale(ab, s));
          if (Dot(off, off) > 1e-12) continue;
          Tri t1 = t, t2 = t;
          t1.p[0] = a, t1.p[1] = v, t1.p[2] = c;
          t2.p[0] = v, t2.p[1] = b, t2.p[2] = c;
          out.push_back(t1);
          out.push_back(t2);
          done = split = true;
          break;
        }
      }
      if (!done) out.push_back(t);
    }
    *tris = std::move(out);
    if (!split) return;
  }
}

// Drops the triangles of (almost) no area, which Room::Validate refuses: those of the model and
// the slivers splitting leaves at collinear points. Returns how many.
uint64_t DropDegenerate(std::vector<Tri>* tris) {
  const size_t before = tris->size();
  tris->erase(std::remove_if(tris->begin(), tris->end(),
                             [](const Tri& t) {
                               const Vec3d n = Cross(t.p[1] - t.p[0], t.p[2] - t.p[0]);
                               return Dot(n, n) < 1e-16;  // area below 5e-9 m^2
                             }),
              tris->end());
  return before - tris->size();
}

// Empty when closed, else what is wrong.
std::string ClosureProblem(const std::vector<Tri>& tris) {
  if (tris.empty()) return "has no triangles";
  const std::map<Edge, int> uses = EdgeUses(tris);
  uint64_t open = 0, shared = 0;
  Vec3d at;
  for (const auto& [e, n] : uses) {
    if (n == 2) continue;
    if (open + shared == 0) at = {e.first.x * 1e-6, e.first.y * 1e-6, e.first.z * 1e-6};
    (n == 1 ? open : shared)++;
  }
  if (open + shared == 0) return "";
  std::string s = "not closed:";
  if (open) s += " " + std::to_string(open) + " open edges";
  if (shared)
    s += std::string(open ? "," : "") + " " + std::to_string(shared) + " edges of 3+ faces";
  return s + " (one near " + Where(at) + ")";
}

// A vertical rectangular face of a space: the triangles of one plane, joined by their edges,
// that together cover a rectangle with vertical sides (two, or a fan round extra vertices).
struct Quad {
  std::vector<size_t> tris;
  Vec3d corner[4];  // at (u0, z0), (u1, z0), (u1, z1), (u0, z1)
  Vec3d n, u;       // unit normal (into the room) and horizontal tangent
  double u0, u1, z0, z1, plane;
  uint32_t material;
};

std::vector<Quad> VerticalQuads(const std::vector<Tri>& shell) {
  // Vertical surface triangles by plane (direction and offset to a micrometre).
  std::map<std::pair<Key, int64_t>, std::vector<size_t>> planes;
  for (size_t i = 0; i < shell.size(); ++i) {
    const Vec3d n = Normal(shell[i].p);
    if (std::fabs(n.z) > 1e-6 || shell[i].to != kSurface || Dot(n, n) == 0) continue;
    const Key dir{std::llround(n.x * 1e6), std::llround(n.y * 1e6), 0};
    planes[{dir, std::llround(Dot(shell[i].p[0], n) * 1e6)}].push_back(i);
  }
  std::vector<Quad> quads;
  for (const auto& [plane, members] : planes) {
    // Connected pieces of the plane.
    std::map<Edge, std::vector<size_t>> by_edge;
    for (size_t i : members) {
      for (int k = 0; k < 3; ++k)
        by_edge[EdgeOf(shell[i].p[k], shell[i].p[(k + 1) % 3])].push_back(i);
    }
    std::map<size_t, bool> seen;
    for (size_t seed : members) {
      if (seen[seed]) continue;
      std::vector<size_t> stack = {seed}, piece;
      seen[seed] = true;
      while (!stack.empty()) {
        const size_t t = stack.back();
        stack.pop_back();
        piece.push_back(t);
        for (int k = 0; k < 3; ++k) {
          for (size_t n : by_edge[EdgeOf(shell[t].p[k], shell[t].p[(k + 1) % 3])]) {
            if (!seen[n]) seen[n] = true, stack.push_back(n);
          }
        }
      }
      Quad q;
      q.n = Normal(shell[seed].p);
      q.u = Vec3d(-q.n.y, q.n.x, 0);
      q.u = Scale(q.u, 1 / Length(q.u));
      q.u0 = q.z0 = INFINITY;
      q.u1 = q.z1 = -INFINITY;
      double area = 0;
      for (size_t t : piece) {
        for (const Vec3d& p : shell[t].p) {
          q.u0 = std::min(q.u0, Dot(p, q.u)), q.u1 = std::max(q.u1, Dot(p, q.u));
          q.z0 = std::min(q.z0, p.z), q.z1 = std::max(q.z1, p.z);
        }
        area += Length(Cross(shell[t].p[1] - shell[t].p[0], shell[t].p[2] - shell[t].p[0])) / 2;
      }
      const double rect = (q.u1 - q.u0) * (q.z1 - q.z0);
      if (!(rect > 0) || std::fabs(area - rect) > 1e-6 * rect + 1e-9) continue;  // not a rectangle
      q.plane = Dot(shell[seed].p[0], q.n);
      const Vec3d base = shell[seed].p[0];
      auto at = [&](double u, double z) {
        for (size_t t : piece) {
          for (const Vec3d& p : shell[t].p) {
            if (std::fabs(Dot(p, q.u) - u) < 1e-6 && std::fabs(p.z - z) < 1e-6) return p;
          }
        }
        return base + Scale(q.u, u - Dot(base, q.u)) + Vec3d(0, 0, z - base.z);
      };
      q.corner[0] = at(q.u0, q.z0), q.corner[1] = at(q.u1, q.z0);
      q.corner[2] = at(q.u1, q.z1), q.corner[3] = at(q.u0, q.z1);
      q.tris = piece;
      q.material = shell[seed].material;
      quads.push_back(q);
    }
  }
  return quads;
}

// A hole to cut in a quad, in its (u, z) coordinates; `to` is the room behind it or kOutside.
constexpr int64_t kOutside = -2;
struct Hole {
  double u0, u1, z0, z1;
  int64_t to;
  std::string what;
};

// The quad with its holes cut, as triangles facing like the quad: the grid of every hole's edges,
// each cell a wall quad or part of a hole's cover. Grid points on the quad's edges are T-junctions
// with the faces beside it, which SplitTJunctions then splits.
void CutQuad(const Quad& q, const std::vector<Hole>& holes, uint32_t window_material,
             std::vector<Tri>* out) {
  std::vector<double> us = {q.u0, q.u1}, zs = {q.z0, q.z1};
  for (const Hole& h : holes) {
    us.push_back(h.u0), us.push_back(h.u1), zs.push_back(h.z0), zs.push_back(h.z1);
  }
  auto dedupe = [](std::vector<double>* v) {
    std::sort(v->begin(), v->end());
    std::vector<double> kept;
    for (double x : *v) {
      if (kept.empty() || x - kept.back() > 1e-6) kept.push_back(x);
    }
    *v = std::move(kept);
  };
  dedupe(&us), dedupe(&zs);
  auto at = [&](double u, double z) {  // the quad's own corners exactly as the model has them
    for (const Vec3d& c : q.corner) {
      if (std::fabs(Dot(c, q.u) - u) < 1e-6 && std::fabs(c.z - z) < 1e-6) return c;
    }
    const Vec3d base = q.corner[0];
    return base + Scale(q.u, u - Dot(base, q.u)) + Vec3d(0, 0, z - base.z);
  };
  auto emit = [&](Vec3d a, Vec3d b, Vec3d c, uint32_t material, int64_t to) {
    Tri t;
    t.p[0] = a, t.p[1] = b, t.p[2] = c;
    if (Dot(Normal(t.p), q.n) < 0) std::swap(t.p[1], t.p[2]);
    t.material = material;
    t.to = to;
    out->push_back(t);
  };
  for (size_t i = 0; i + 1 < us.size(); ++i) {
    for (size_t j = 0; j + 1 < zs.size(); ++j) {
      const double uc = (us[i] + us[i + 1]) / 2, zc = (zs[j] + zs[j + 1]) / 2;
      uint32_t material = q.material;
      int64_t to = kSurface;
      for (const Hole& h : holes) {
        if (uc > h.u0 && uc < h.u1 && zc > h.z0 && zc < h.z1) {
          if (h.to == kOutside)
            material = window_material;
          else
            to = h.to;
        }
      }
      const Vec3d a = at(us[i], zs[j]), b = at(us[i + 1], zs[j]), c = at(us[i + 1], zs[j + 1]),
                  d = at(us[i], zs[j + 1]);
      emit(a, b, c, material, to);
      emit(a, c, d, material, to);
    }
  }
}

bool IsFurnitureKind(const std::string& kind) {
  static const char* kinds[] = {"IfcFurnishingElement",
                                "IfcFurniture",
                                "IfcSystemFurnitureElement",
                                "IfcBuildingElementProxy",
                                "IfcFlowTerminal",
                                "IfcSanitaryTerminal",
                                "IfcLightFixture",
                                "IfcStair",
                                "IfcStairFlight",
                                "IfcRailing",
                                "IfcColumn"};
  for (const char* k : kinds) {
    if (kind == k) return true;
  }
  return false;
}

// IFC: spaces, their walls cut for doors and windows.
void PlanIfcRooms(const Model& model, const ImportOptions& options, const ShellMaterials& sm,
                  std::vector<RoomPlan>* rooms, ImportSummary* summary) {
  std::vector<std::vector<Quad>> quads;
  for (const Piece& p : model.pieces) {
    if (p.kind != "IfcSpace" || p.tris.empty()) continue;
    RoomPlan r;
    r.name = p.label.empty() ? p.name : p.label;
    r.storey = p.storey;
    r.shell = p.tris;
    WeldVertices(&r.shell);
    DropDegenerate(&r.shell);
    FaceInward(&r.shell);
    for (Tri& t : r.shell) {
      const double nz = Normal(t.p).z;
      t.material = nz > 0.7 ? sm.floor : (nz < -0.7 ? sm.ceiling : sm.wall);
    }
    r.lo = p.lo, r.hi = p.hi;
    quads.push_back(VerticalQuads(r.shell));
    rooms->push_back(std::move(r));
  }
  // Holes per room and quad.
  std::vector<std::map<size_t, std::vector<Hole>>> holes(rooms->size());
  uint64_t openings_without_geometry = 0;
  // Spaces that touch with no wall between them (an open plan: a living room and its kitchen)
  // share the faces where they touch: those parts become portals between the two.
  for (size_t a = 0; a < rooms->size(); ++a) {
    for (size_t b = a + 1; b < rooms->size(); ++b) {
      const RoomPlan &ra = (*rooms)[a], &rb = (*rooms)[b];
      if (ra.lo.x > rb.hi.x + 1e-3 || rb.lo.x > ra.hi.x + 1e-3 || ra.lo.y > rb.hi.y + 1e-3 ||
          rb.lo.y > ra.hi.y + 1e-3 || ra.lo.z > rb.hi.z + 1e-3 || rb.lo.z > ra.hi.z + 1e-3) {
        continue;
      }
      for (size_t i = 0; i < quads[a].size(); ++i) {
        for (size_t j = 0; j < quads[b].size(); ++j) {
          const Quad &qa = quads[a][i], &qb = quads[b][j];
          // Facing each other on one plane: qb's u runs against qa's.
          if (Dot(qa.n, qb.n) > -1 + 1e-9 || std::fabs(qa.plane + qb.plane) > 1e-4) continue;
          Hole h;
          h.u0 = std::max(qa.u0, -qb.u1), h.u1 = std::min(qa.u1, -qb.u0);
          h.z0 = std::max(qa.z0, qb.z0), h.z1 = std::min(qa.z1, qb.z1);
          if (h.u1 - h.u0 < 0.2 || h.z1 - h.z0 < 0.2) continue;
          h.what = "open boundary " + ra.name + " / " + rb.name;
          h.to = int64_t(b);
          holes[a][i].push_back(h);
          Hole g = h;
          g.u0 = -h.u1, g.u1 = -h.u0;
          g.to = int64_t(a);
          holes[b][j].push_back(g);
        }
      }
    }
  }
  for (const Piece& e : model.pieces) {
    const bool door = e.kind == "IfcDoor", window = e.kind == "IfcWindow";
    if (e.kind == "IfcOpeningElement" && e.tris.empty()) ++openings_without_geometry;
    if ((!door && !window) || e.tris.empty()) continue;
    if (door && !options.doors_open) continue;
    struct Candidate {
      size_t room, quad;
      double distance;
      Hole hole;
    };
    std::vector<Candidate> found;
    const Vec3d corners[8] = {{e.lo.x, e.lo.y, e.lo.z}, {e.hi.x, e.lo.y, e.lo.z},
                              {e.lo.x, e.hi.y, e.lo.z}, {e.hi.x, e.hi.y, e.lo.z},
                              {e.lo.x, e.lo.y, e.hi.z}, {e.hi.x, e.lo.y, e.hi.z},
                              {e.lo.x, e.hi.y, e.hi.z}, {e.hi.x, e.hi.y, e.hi.z}};
    for (size_t r = 0; r < rooms->size(); ++r) {
      Candidate best{0, 0, INFINITY, {}};
      for (size_t qi = 0; qi < quads[r].size(); ++qi) {
        const Quad& q = quads[r][qi];
        double n0 = INFINITY, n1 = -INFINITY, a0 = INFINITY, a1 = -INFINITY;
        for (const Vec3d& c : corners) {
          n0 = std::min(n0, Dot(c, q.n)), n1 = std::max(n1, Dot(c, q.n));
          a0 = std::min(a0, Dot(c, q.u)), a1 = std::max(a1, Dot(c, q.u));
        }
        // The element stands in the wall whose face this is: within 12 cm of its box.
        constexpr double kReach = 0.12, kMinSize = 0.2;
        if (q.plane < n0 - kReach || q.plane > n1 + kReach) continue;
        Hole h;
        h.u0 = std::max(a0, q.u0), h.u1 = std::min(a1, q.u1);
        h.z0 = std::max(e.lo.z, q.z0), h.z1 = std::min(e.hi.z, q.z1);
        if (h.u1 - h.u0 < kMinSize || h.z1 - h.z0 < kMinSize) continue;
        const double d = std::fabs(q.plane - (n0 + n1) / 2);
        if (d < best.distance) best = Candidate{r, qi, d, h};
      }
      if (best.distance < INFINITY) found.push_back(best);
    }
    const std::string what = e.kind + " " + e.label;
    if (found.empty()) {
      summary->problems.push_back(what + ": meets the wall of no space, not used");
      continue;
    }
    std::sort(found.begin(), found.end(),
              [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
    if (found.size() > 2) {
      summary->problems.push_back(what + ": meets the walls of " + std::to_string(found.size()) +
                                  " spaces, joins the nearest two");
      found.resize(2);
    }
    if (found.size() == 1) {
      found[0].hole.to = kOutside;
    } else {
      found[0].hole.to = int64_t(found[1].room);
      found[1].hole.to = int64_t(found[0].room);
    }
    for (Candidate& c : found) {
      c.hole.what = what;
      std::vector<Hole>& list = holes[c.room][c.quad];
      bool overlaps = false;
      for (const Hole& o : list) {
        overlaps |= c.hole.u0 < o.u1 && o.u0 < c.hole.u1 && c.hole.z0 < o.z1 && o.z0 < c.hole.z1;
      }
      if (overlaps) {
        summary->problems.push_back(what + ": overlaps another opening in the wall of " +
                                    (*rooms)[c.room].name + ", left closed there");
        continue;
      }
      list.push_back(c.hole);
      if (c.hole.to == kOutside) (door ? summary->outer_doors : summary->windows)++;
    }
  }
  if (openings_without_geometry) {
    summary->problems.push_back(std::to_string(openings_without_geometry) +
                                " IfcOpeningElement: no geometry in Assimp's output (their "
                                "doors and windows are used instead)");
  }
  if (model.subtracted_openings) {
    summary->problems.push_back(std::to_string(model.subtracted_openings) +
                                " IfcOpeningElement: subtracted from their walls by IFC++, no "
                                "geometry of their own (their doors and windows are used instead)");
  }
  for (size_t r = 0; r < rooms->size(); ++r) {
    if (holes[r].empty()) continue;
    std::vector<bool> drop((*rooms)[r].shell.size(), false);
    std::vector<Tri> cut;
    for (const auto& [qi, list] : holes[r]) {
      const Quad& q = quads[r][qi];
      for (size_t t : q.tris) drop[t] = true;
      CutQuad(q, list, sm.window, &cut);
    }
    std::vector<Tri> shell;
    for (size_t i = 0; i < drop.size(); ++i) {
      if (!drop[i]) shell.push_back((*rooms)[r].shell[i]);
    }
    shell.insert(shell.end(), cut.begin(), cut.end());
    SplitTJunctions(&shell);
    (*rooms)[r].shell = std::move(shell);
  }
  // Furniture: in the space holding the centre of its box (the smallest, if several do).
  for (size_t i = 0; i < model.pieces.size(); ++i) {
    const Piece& p = model.pieces[i];
    if (!IsFurnitureKind(p.kind) || p.tris.empty()) continue;
    const Vec3d c = p.Centre();
    int64_t best = -1;
    double best_volume = INFINITY;
    for (size_t r = 0; r < rooms->size(); ++r) {
      const RoomPlan& room = (*rooms)[r];
      if (c.x < room.lo.x || c.y < room.lo.y || c.z < room.lo.z || c.x > room.hi.x ||
          c.y > room.hi.y || c.z > room.hi.z) {
        continue;
      }
      const Vec3d d = room.hi - room.lo;
      if (d.x * d.y * d.z < best_volume) best = int64_t(r), best_volume = d.x * d.y * d.z;
    }
    if (best < 0) {
      summary->problems.push_back(p.kind + " " + p.label + ": in no space, left out");
    } else {
      (*rooms)[size_t(best)].furniture.push_back(i);
    }
  }
}

// room:/portal:/window: groups, or the whole model as one room.
void PlanNamedRooms(const Model& model, const ShellMaterials& sm, std::vector<RoomPlan>* rooms,
                    ImportSummary* summary) {
  std::map<std::string, size_t> by_name, by_export_id;
  for (const Piece& p : model.pieces) {
    if (p.kind != "room" || p.tris.empty()) continue;
    if (by_name.count(p.label)) {
      summary->problems.push_back("room:" + p.label + ": named twice, the second left out");
      continue;
    }
    RoomPlan r;
    r.name = p.label;
    r.storey = p.storey;
    r.shell = p.tris;
    FaceInward(&r.shell);
    r.lo = p.lo, r.hi = p.hi;
    by_name[p.label] = rooms->size();
    if (!p.export_id.empty()) by_export_id[p.export_id] = rooms->size();
    rooms->push_back(std::move(r));
  }
  const bool whole = rooms->empty();
  if (whole) {
    RoomPlan r;
    r.name = "model";
    for (const Piece& p : model.pieces) {
      r.shell.insert(r.shell.end(), p.tris.begin(), p.tris.end());
      r.lo = Min(r.lo, p.lo), r.hi = Max(r.hi, p.hi);
    }
    FaceInward(&r.shell);
    rooms->push_back(std::move(r));
    return;
  }
  for (size_t i = 0; i < model.pieces.size(); ++i) {
    const Piece& p = model.pieces[i];
    if (p.kind == "room" || p.tris.empty()) continue;
    if (p.kind == "portal") {
      const size_t colon = p.label.find(':');
      const std::string a = p.label.substr(0, colon);
      const std::string b = colon == std::string::npos ? "" : p.label.substr(colon + 1);
      if (!by_name.count(a) || !by_name.count(b) || a == b) {
        summary->problems.push_back(p.name + ": does not name two rooms of the model, not used");
        continue;
      }
      for (const auto& [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
        for (Tri t : p.tris) {
          t.to = int64_t(by_name[to]);
          (*rooms)[by_name[from]].shell.push_back(t);
        }
      }
      continue;
    }
    if (p.kind == "exported portal") {
      const size_t colon = p.label.find(':');
      auto from = by_export_id.find(p.label.substr(0, colon));
      auto to = by_export_id.find(p.label.substr(colon + 1));
      if (from == by_export_id.end() || to == by_export_id.end()) {
        summary->problems.push_back(p.name + ": does not name two rooms of the model, not used");
        continue;
      }
      for (Tri t : p.tris) {
        t.to = int64_t(to->second);
        (*rooms)[from->second].shell.push_back(t);
      }
      continue;
    }
    if (p.kind == "window") {
      if (!by_name.count(p.label)) {
        summary->problems.push_back(p.name + ": names no room of the model, not used");
        continue;
      }
      summary->windows++;
      for (Tri t : p.tris) {
        t.material = sm.window;
        (*rooms)[by_name[p.label]].shell.push_back(t);
      }
      continue;
    }
    const Vec3d c = p.Centre();
    int64_t best = -1;
    for (size_t r = 0; r < rooms->size() && best < 0; ++r) {
      const RoomPlan& room = (*rooms)[r];
      if (c.x >= room.lo.x && c.y >= room.lo.y && c.z >= room.lo.z && c.x <= room.hi.x &&
          c.y <= room.hi.y && c.z <= room.hi.z) {
        best = int64_t(r);
      }
    }
    if (best < 0) {
      summary->problems.push_back("object " + p.name + ": in no room, left out");
    } else {
      (*rooms)[size_t(best)].furniture.push_back(i);
    }
  }
}

// Rooms found in the model's geometry (find_rooms.h): the structure is what is not a space,
// an opening, a door or window, or furniture (by IFC class); every piece but spaces and openings
// may give furniture.
void PlanFoundRooms(const Model& model, const ImportOptions& options, const ShellMaterials& sm,
                    std::vector<RoomPlan>* rooms, ImportSummary* summary) {
  std::vector<Vec3d> corners;
  std::vector<FindPart> parts;
  std::vector<std::pair<uint32_t, uint32_t>> origin;  // (piece, triangle)
  for (size_t i = 0; i < model.pieces.size(); ++i) {
    const Piece& p = model.pieces[i];
    const std::string& k = p.kind;
    if (k == "IfcSpace" || k == "IfcOpeningElement" || k == "portal" || k == "window" ||
        k == "exported portal") {
      continue;
    }
    const FindPart part = k == "IfcDoor" || k == "IfcWindow"
                              ? FindPart::kOpening
                              : (IsFurnitureKind(k) ? FindPart::kOther : FindPart::kStructure);
    for (size_t t = 0; t < p.tris.size(); ++t) {
      for (const Vec3d& v : p.tris[t].p) corners.push_back(v);
      parts.push_back(part);
      origin.emplace_back(uint32_t(i), uint32_t(t));
    }
  }
  FoundBuilding found;
  FindRooms(corners, parts, options.cell, &found);
  for (const FoundRoom& f : found.rooms) {
    RoomPlan r;
    r.name = f.name;
    r.storey = int(f.storey);
    r.lo = f.lo, r.hi = f.hi;
    r.found = true;
    for (const FoundTri& ft : f.shell) {
      Tri t;
      for (int k = 0; k < 3; ++k) t.p[k] = ft.p[k];
      switch (ft.kind) {
        case FoundTri::Kind::kFloor:
          t.material = sm.floor;
          break;
        case FoundTri::Kind::kCeiling:
          t.material = sm.ceiling;
          break;
        case FoundTri::Kind::kWindow:
          t.material = sm.window;
          break;
        case FoundTri::Kind::kPortal:  // --doors closed: the door is wall
          if (options.doors_open) {
            t.to = ft.to;
          } else {
            t.material = sm.wall;
          }
          break;
        case FoundTri::Kind::kWall:
          t.material = sm.wall;
          break;
      }
      r.shell.push_back(t);
    }
    std::vector<uint32_t> pieces;
    for (uint32_t i : f.furniture) {
      r.loose_furniture.push_back(model.pieces[origin[i].first].tris[origin[i].second]);
      pieces.push_back(origin[i].first);
    }
    std::sort(pieces.begin(), pieces.end());
    r.loose_pieces = uint64_t(std::unique(pieces.begin(), pieces.end()) - pieces.begin());
    rooms->push_back(std::move(r));
  }
  summary->windows += found.windows;
  summary->outer_doors += found.outer_doors;
  summary->found = found.lines;
  summary->problems.insert(summary->problems.end(), found.problems.begin(), found.problems.end());
}

// The distance along d at which the ray from p crosses t (Moller-Trumbore), or -1.
double RayCrossing(const Tri& t, Vec3d p, Vec3d d) {
  const Vec3d e1 = t.p[1] - t.p[0], e2 = t.p[2] - t.p[0], h = Cross(d, e2);
  const double det = Dot(e1, h);
  if (std::fabs(det) < 1e-15) return -1;
  const Vec3d s0 = p - t.p[0];
  const double u = Dot(s0, h) / det;
  if (u < 0 || u > 1) return -1;
  const Vec3d q = Cross(s0, e1);
  const double v = Dot(d, q) / det;
  if (v < 0 || u + v > 1) return -1;
  const double along = Dot(e2, q) / det;
  return along > 0 ? along : -1;
}

// Whether p lies inside the closed shell: the parity of the shell's crossings by a ray from p
// (in a direction no axis-aligned face is parallel to).
bool Inside(const std::vector<Tri>& shell, Vec3d p) {
  const Vec3d d = Scale(Vec3d(0.1234, 0.0567, 1), 1 / Length(Vec3d(0.1234, 0.0567, 1)));
  int crossings = 0;
  for (const Tri& t : shell) crossings += RayCrossing(t, p, d) > 0;
  return crossings % 2 == 1;
}

// Where a ceiling light of `side` metres goes: 2 cm under the ceiling above the middle of the
// room's box, or else under the centre of the largest triangle facing down, the first such place
// where the light lies inside the room at its centre and corners (an L-shaped room's middle, a
// sloped or stepped ceiling can put it outside). False when none does.
bool CeilingLightCorner(const RoomPlan& r, double side, Vec3d* corner) {
  std::vector<std::pair<double, const Tri*>> ceilings;
  for (const Tri& t : r.shell) {
    if (t.to != kSurface) continue;
    const Vec3d n = Cross(t.p[1] - t.p[0], t.p[2] - t.p[0]);
    const double area = Length(n) / 2;
    if (area > 0 && n.z / (2 * area) < -0.7) ceilings.emplace_back(area, &t);
  }
  std::sort(ceilings.begin(), ceilings.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  // First the middle of the room's box under the ceiling straight above it, then the centres of
  // the ceiling's triangles, largest first.
  std::vector<Vec3d> centres;
  const Vec3d middle(0.5 * (r.lo.x + r.hi.x), 0.5 * (r.lo.y + r.hi.y), r.lo.z + 0.01);
  double up = INFINITY;
  for (const auto& [area, t] : ceilings) {
    const double along = RayCrossing(*t, middle, Vec3d(0, 0, 1));
    if (along > 0) up = std::min(up, along);
  }
  if (up < INFINITY) centres.push_back(middle + Vec3d(0, 0, up));
  for (const auto& [area, t] : ceilings) {
    centres.push_back(Scale(t->p[0] + t->p[1] + t->p[2], 1.0 / 3));
  }
  for (const Vec3d& centre : centres) {
    const Vec3d c = centre + Vec3d(-side / 2, -side / 2, -0.02);
    bool inside = Inside(r.shell, centre + Vec3d(0, 0, -0.02));
    for (double dx : {0.0, side}) {
      for (double dy : {0.0, side}) inside = inside && Inside(r.shell, c + Vec3d(dx, dy, 0));
    }
    if (inside) {
      *corner = c;
      return true;
    }
  }
  return false;
}

// Whether Room::Validate takes the triangle once in room-local floats (schema/room.cc HasArea:
// twice its area above 1e-12 of its longest edge squared).
bool HasFloatArea(Vec3d origin, const Tri& t) {
  const Vec3f a = (t.p[0] - origin).ToFloat(), b = (t.p[1] - origin).ToFloat(),
              c = (t.p[2] - origin).ToFloat();
  const Vec3d ab(b - a), ac(c - a), bc(c - b);
  const Vec3d n = Cross(ab, ac);
  const double longest2 = std::max({Dot(ab, ab), Dot(ac, ac), Dot(bc, bc)});
  return Dot(n, n) > 1e-24 * longest2 * longest2 && Dot(n, n) > 0;
}

}  // namespace

Status ImportModel(const std::string& file, const ImportOptions& options, BuildingDb* db,
                   ImportSummary* summary) {
  *summary = ImportSummary();
  if (options.rooms != "auto" && options.rooms != "find") {
    return Status::InvalidArgument("rooms: '" + options.rooms + "' (auto or find)");
  }
  if (!(options.cell >= 0.005 && options.cell <= 1)) {
    return Status::InvalidArgument("cell: " + std::to_string(options.cell) +
                                   " m (from 0.005 to 1)");
  }
  if (options.lights != "ceiling" && options.lights != "none") {
    return Status::InvalidArgument("lights: '" + options.lights + "' (ceiling or none)");
  }
  if (options.ifc_reader != "auto" && options.ifc_reader != "ifcplusplus") {
    return Status::InvalidArgument("ifc_reader: '" + options.ifc_reader +
                                   "' (auto or ifcplusplus)");
  }
  Model model;
  CELLAR_RETURN_IF_ERROR(ReadModel(file, options, &model));
  summary->problems = model.problems;
  const ShellMaterials sm = AddShellMaterials(&model);
  if (!options.materials_file.empty()) {
    CELLAR_RETURN_IF_ERROR(ApplyMaterialsFile(options.materials_file, &model));
  }
  uint64_t model_triangles = 0;
  for (const Piece& p : model.pieces) model_triangles += p.tris.size();
  if (model_triangles == 0) {
    return Status::InvalidArgument(file + ": not a model Cellar can read (no triangles in it)");
  }
  std::vector<RoomPlan> rooms;
  const bool find = options.rooms == "find";
  bool named = false;
  for (const Piece& p : model.pieces) named |= p.kind == "room" && !p.tris.empty();
  if (model.ifc && !find) {
    summary->rooms_from = "IfcSpace";
    PlanIfcRooms(model, options, sm, &rooms, summary);
  } else if (named && !find) {
    PlanNamedRooms(model, sm, &rooms, summary);
    summary->rooms_from = "room groups";
  } else {
    summary->rooms_from = "found";
    PlanFoundRooms(model, options, sm, &rooms, summary);
    if (rooms.empty() && !find) {
      // Nothing found (no floor with room above it): the whole model, closed, is the room.
      summary->problems = model.problems;
      summary->found.clear();
      PlanNamedRooms(model, sm, &rooms, summary);
      summary->rooms_from = "whole model";
    } else if (rooms.empty()) {
      std::string first = summary->problems.empty() ? "" : ": " + summary->problems.front();
      return Status::InvalidArgument(file + ": no room found (" +
                                     std::to_string(summary->found.size()) + " storeys" + first +
                                     ")");
    }
  }
  // The check every room passes: closed once its portals and windows are counted.
  for (RoomPlan& r : rooms) {
    // Models cut their walls round doors as they please; the splitting is quadratic in the open
    // edges, so a huge unnamed model is checked as it is.
    // A triangle of no area (the model's slivers) leaves, once dropped, a T-junction at its
    // middle vertex, which the splitting closes.
    WeldVertices(&r.shell);
    DropDegenerate(&r.shell);
    if (r.shell.size() <= 20000 && !r.found) SplitTJunctions(&r.shell);
    DropDegenerate(&r.shell);
    const std::string problem = ClosureProblem(r.shell);
    if (!problem.empty()) {
      r.kept = false;
      summary->problems.push_back("room " + r.name + ": " + problem + ", left out");
    }
  }
  // Floors by height: storeys (or, without them, one floor) in the order of their lowest room.
  std::map<int, double> storey_z;
  for (const RoomPlan& r : rooms) {
    if (!r.kept) continue;
    auto it = storey_z.find(r.storey);
    storey_z[r.storey] = it == storey_z.end() ? r.lo.z : std::min(it->second, r.lo.z);
  }
  std::vector<std::pair<double, int>> order;
  for (const auto& [s, z] : storey_z) order.emplace_back(z, s);
  std::sort(order.begin(), order.end());
  std::map<int, uint32_t> floor_of;
  for (size_t i = 0; i < order.size(); ++i) floor_of[order[i].second] = uint32_t(i);
  std::vector<size_t> kept;
  for (size_t i = 0; i < rooms.size(); ++i) {
    if (!rooms[i].kept) continue;
    rooms[i].floor = floor_of[rooms[i].storey];
    kept.push_back(i);
  }
  if (kept.empty()) {
    std::string first = summary->problems.empty() ? "" : ": " + summary->problems.front();
    return Status::InvalidArgument(file + ": no closed room (" + std::to_string(rooms.size()) +
                                   " found" + first + ")");
  }
  // Found rooms keep the finder's order ("S0 room 10" after "S0 room 9"), the others by name.
  std::sort(kept.begin(), kept.end(), [&](size_t a, size_t b) {
    const size_t fa = rooms[a].found ? a : 0, fb = rooms[b].found ? b : 0;
    return std::tie(rooms[a].floor, fa, rooms[a].name) <
           std::tie(rooms[b].floor, fb, rooms[b].name);
  });
  for (size_t i = 0; i < kept.size(); ++i) rooms[kept[i]].id = uint32_t(i);
  // Portals to rooms left out become wall.
  for (size_t i : kept) {
    bool closed_one = false;
    for (Tri& t : rooms[i].shell) {
      if (t.to >= 0 && !rooms[size_t(t.to)].kept) {
        t.to = kSurface;
        closed_one = true;
      }
    }
    if (closed_one) {
      summary->problems.push_back("room " + rooms[i].name +
                                  ": a door to a room left out is closed");
    }
  }

  BuildingWriter writer(db, uint32_t(kept.size()), {});
  uint32_t light_id = 0;
  std::vector<View> views;
  double view_area = 0;
  for (size_t i : kept) {
    const RoomPlan& r = rooms[i];
    RoomBuilder b(r.id, r.name, r.floor, r.lo);
    std::map<uint32_t, uint16_t> local;
    auto material = [&](uint32_t m) {
      auto it = local.find(m);
      if (it != local.end()) return it->second;
      const uint16_t index = b.AddMaterial(model.materials[m]);
      local.emplace(m, index);
      return index;
    };
    std::map<uint32_t, int> portal_seen;
    uint64_t no_area = 0;
    for (const Tri& t : r.shell) {
      if (!HasFloatArea(r.lo, t)) {
        ++no_area;
        continue;
      }
      if (t.to >= 0) {
        b.AddPortalTriangle(rooms[size_t(t.to)].id, t.p[0], t.p[1], t.p[2]);
        portal_seen[rooms[size_t(t.to)].id] = 1;
      } else {
        b.AddTriangle(t.p[0], t.p[1], t.p[2], material(t.material));
      }
    }
    summary->portals += uint32_t(portal_seen.size());
    for (size_t pi : r.furniture) {
      for (const Tri& t : model.pieces[pi].tris) {
        if (!HasFloatArea(r.lo, t)) {
          ++no_area;
          continue;
        }
        b.AddTriangle(t.p[0], t.p[1], t.p[2], material(t.material));
      }
      summary->furniture++;
    }
    for (const Tri& t : r.loose_furniture) {
      if (!HasFloatArea(r.lo, t)) {
        ++no_area;
        continue;
      }
      b.AddTriangle(t.p[0], t.p[1], t.p[2], material(t.material));
    }
    summary->furniture += r.loose_pieces;
    if (options.lights == "ceiling") {
      const Vec3d size = r.hi - r.lo;
      const double side = std::min(0.6, 0.3 * std::min(size.x, size.y));
      Vec3d corner;
      if (CeilingLightCorner(r, side, &corner)) {
        const Vec3d centre = corner + Vec3d(side / 2, side / 2, 0);
        const float w = float(options.light_watts);
        // Cross((0, s, 0), (s, 0, 0)) = (0, 0, -s^2): it faces down.
        b.AddRectLight(light_id++, corner, {0, side, 0}, {side, 0, 0}, {w, w, w});
        // The default view: from under the light of the widest room of the lowest floor, at
        // eye height, along the room's longer side towards its far end.
        const double area = size.x * size.y;
        if (r.floor == 0 && area > view_area) {
          view_area = area;
          View v;
          v.name = "default";
          v.room = r.id;
          v.eye = {centre.x, centre.y, r.lo.z + 1.5};
          const bool along_x = size.x >= size.y;
          const double lo = along_x ? r.lo.x : r.lo.y, hi = along_x ? r.hi.x : r.hi.y;
          const double at = along_x ? centre.x : centre.y;
          const double far = hi - at > at - lo ? hi - 0.05 : lo + 0.05;
          v.target =
              along_x ? Vec3d(far, centre.y, r.lo.z + 1.0) : Vec3d(centre.x, far, r.lo.z + 1.0);
          views.assign(1, v);
        }
      } else {
        summary->problems.push_back("room " + r.name +
                                    ": no ceiling to hang its light under, no light");
      }
    }
    if (b.dropped_triangles() + no_area) {
      summary->problems.push_back("room " + r.name + ": " +
                                  std::to_string(b.dropped_triangles() + no_area) +
                                  " degenerate triangles dropped");
    }
    Room room = b.Finish();
    summary->triangles += room.SurfaceTriangleCount();
    Status s = writer.WriteRoom(room);
    if (!s.ok()) return Status::InvalidArgument(file + ": room " + r.name + ": " + s.message());
  }
  summary->portals /= 2;  // each seen from both rooms
  summary->rooms = uint32_t(kept.size());
  summary->floors = uint32_t(order.size());
  summary->lights = light_id;
  if (views.empty()) {
    View v;
    v.name = "default";
    const RoomPlan& r = rooms[kept[0]];
    v.eye = Scale(r.lo + r.hi, 0.5);
    v.target = v.eye + Vec3d(1, 0, 0);
    views.push_back(v);
  }
  std::string base = file.substr(file.rfind('/') == std::string::npos ? 0 : file.rfind('/') + 1);
  nlohmann::json params = {{"file", base},
                           {"rooms_from", summary->rooms_from},
                           {"doors", options.doors_open ? "open" : "closed"},
                           {"lights", options.lights},
                           {"light_watts", options.light_watts}};
  // Only found rooms record the finder's grid, only IFC++ imports their reader: the other
  // imports' meta stays as it was.
  if (summary->rooms_from == "found") params["cell"] = options.cell;
  if (model.reader != "Assimp") params["reader"] = model.reader;
  return writer.Finish("import", params.dump(), 0, summary->floors, views);
}

}  // namespace cellar
