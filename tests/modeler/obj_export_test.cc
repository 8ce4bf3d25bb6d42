#include "modeler/obj_export.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tests/modeler/building_test_util.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

using testing::Preset;
using testing::ReadRooms;

struct ObjFace {
  int v[3];
  std::string group, material;
};

// A minimal OBJ reader: vertices, triangular faces with their group and material, comments.
struct ParsedObj {
  std::vector<Vec3d> vertices;
  std::vector<ObjFace> faces;
  std::vector<std::string> comments;
  std::vector<std::string> groups;  // in order of appearance
  std::string mtllib;
  bool ok = true;
  std::string error;
};

ParsedObj ParseObj(const std::string& path) {
  ParsedObj obj;
  std::ifstream in(path);
  if (!in) {
    obj.ok = false;
    obj.error = "cannot open " + path;
    return obj;
  }
  std::string line, group, material;
  int number = 0;
  auto fail = [&](const std::string& why) {
    if (obj.ok) obj.error = "line " + std::to_string(number) + ": " + why + ": " + line;
    obj.ok = false;
  };
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    std::istringstream s(line);
    std::string tag, extra;
    s >> tag;
    if (tag == "#") {
      obj.comments.push_back(line);
      continue;
    }
    bool read = true;
    if (tag == "v") {
      Vec3d p;
      read = bool(s >> p.x >> p.y >> p.z);
      obj.vertices.push_back(p);
    } else if (tag == "f") {
      ObjFace f{{0, 0, 0}, group, material};
      read = bool(s >> f.v[0] >> f.v[1] >> f.v[2]);
      obj.faces.push_back(f);
    } else if (tag == "g") {
      read = bool(s >> group);
      obj.groups.push_back(group);
    } else if (tag == "usemtl") {
      read = bool(s >> material);
    } else if (tag == "mtllib") {
      read = bool(s >> obj.mtllib);
    } else {
      fail("unknown statement");
    }
    if (!read) fail("malformed");
    if (s >> extra) fail("trailing fields");
  }
  return obj;
}

// newmtl name -> its statements.
std::map<std::string, std::vector<std::string>> ParseMtl(const std::string& path) {
  std::map<std::string, std::vector<std::string>> mtl;
  std::ifstream in(path);
  std::string line, current;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "newmtl") {
      s >> current;
      mtl[current];
    } else if (!tag.empty() && tag != "#") {
      mtl[current].push_back(line);
    }
  }
  return mtl;
}

TEST(Modeler, ObjExportWritesParseableObj) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("two-rooms"));
  ASSERT_NE(db, nullptr);
  ObjExportSummary summary;
  const std::string path = dir.Sub("two-rooms.obj");
  Status s = ExportObj(*db, path, std::nullopt, &summary);
  ASSERT_OK(s);

  const std::vector<Room> rooms = ReadRooms(*db);
  uint64_t vertices = 0, triangles = 0, surface = 0;
  for (const Room& r : rooms) {
    vertices += r.vertices.size();
    triangles += r.triangles.size();
    surface += r.SurfaceTriangleCount();
  }
  EXPECT_EQ(summary.rooms, 2u);
  EXPECT_EQ(summary.triangles, surface);
  EXPECT_EQ(summary.portal_triangles, triangles - surface);
  EXPECT_EQ(summary.lights, 1u);

  const ParsedObj obj = ParseObj(path);
  ASSERT_TRUE(obj.ok) << obj.error;
  EXPECT_EQ(obj.vertices.size(), vertices);
  EXPECT_EQ(obj.faces.size(), triangles);
  for (const ObjFace& f : obj.faces) {
    for (int v : f.v) {
      ASSERT_GE(v, 1);
      ASSERT_LE(v, int(obj.vertices.size()));
    }
  }
  EXPECT_EQ(obj.groups, (std::vector<std::string>{"room_0_room_0", "portal_0_to_1", "room_1_room_1",
                                                  "portal_1_to_0"}));
  uint64_t portal_faces = 0;
  for (const ObjFace& f : obj.faces) portal_faces += f.group.rfind("portal_", 0) == 0;
  EXPECT_EQ(portal_faces, summary.portal_triangles);

  // Every material used is defined in the MTL named by mtllib, beside the OBJ.
  EXPECT_EQ(obj.mtllib, "two-rooms.mtl");
  const auto mtl = ParseMtl(dir.Sub("two-rooms.mtl"));
  for (const ObjFace& f : obj.faces) ASSERT_EQ(mtl.count(f.material), 1u) << f.material;
  ASSERT_EQ(mtl.count("white_paint"), 1u);
  EXPECT_EQ(mtl.at("white_paint")[0], "Kd 0.72 0.71 0.68");

  int light_lines = 0;
  for (const std::string& c : obj.comments) {
    if (c.rfind("# light ", 0) != 0) continue;
    ++light_lines;
    EXPECT_EQ(c, "# light 0 point position 2.000000 2.000000 2.500000 power 100 100 100 W");
  }
  EXPECT_EQ(light_lines, 1);
}

TEST(Modeler, ObjExportOfOneRoomUsesWorldCoordinates) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("two-rooms"));
  ASSERT_NE(db, nullptr);
  ObjExportSummary summary;
  const std::string path = dir.Sub("room1.obj");
  ASSERT_OK(ExportObj(*db, path, 1u, &summary));
  const Room room1 = ReadRooms(*db)[1];
  const ParsedObj obj = ParseObj(path);
  ASSERT_TRUE(obj.ok) << obj.error;
  EXPECT_EQ(summary.rooms, 1u);
  EXPECT_EQ(summary.lights, 0u);
  EXPECT_EQ(obj.vertices.size(), room1.vertices.size());
  EXPECT_EQ(obj.faces.size(), room1.triangles.size());
  EXPECT_EQ(obj.groups, (std::vector<std::string>{"room_1_room_1", "portal_1_to_0"}));
  for (size_t i = 0; i < obj.vertices.size(); ++i) {
    const Vec3d world = room1.origin + Vec3d(room1.vertices[i]);
    EXPECT_NEAR(obj.vertices[i].x, world.x, 1e-6);
    EXPECT_NEAR(obj.vertices[i].y, world.y, 1e-6);
    EXPECT_NEAR(obj.vertices[i].z, world.z, 1e-6);
    EXPECT_GE(obj.vertices[i].x, 4.0 - 1e-6);
    EXPECT_LE(obj.vertices[i].x, 8.0 + 1e-6);
  }
}

// The OBJ keeps the winding: the box's faces all face its centre.
TEST(Modeler, ObjExportNormalsFaceIntoTheBox) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("box"));
  ASSERT_NE(db, nullptr);
  const std::string path = dir.Sub("box.obj");
  ASSERT_OK(ExportObj(*db, path, std::nullopt, nullptr));
  const ParsedObj obj = ParseObj(path);
  ASSERT_TRUE(obj.ok) << obj.error;
  ASSERT_EQ(obj.faces.size(), 12u);
  const Vec3d centre{2, 2, 1.5};
  for (const ObjFace& f : obj.faces) {
    const Vec3d a = obj.vertices[f.v[0] - 1], b = obj.vertices[f.v[1] - 1],
                c = obj.vertices[f.v[2] - 1];
    const Vec3d e1 = b - a, e2 = c - a;
    const Vec3d n{e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x};
    const Vec3d to_centre = centre - a;
    EXPECT_GT(n.x * to_centre.x + n.y * to_centre.y + n.z * to_centre.z, 0.0);
  }
}

TEST(Modeler, ObjExportWritesMaterialsAndLightsOfLShape) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("lshape"));
  ASSERT_NE(db, nullptr);
  const std::string path = dir.Sub("lshape.obj");
  ObjExportSummary summary;
  ASSERT_OK(ExportObj(*db, path, std::nullopt, &summary));
  EXPECT_EQ(summary.rooms, 27u);
  EXPECT_EQ(summary.lights, 24u);
  EXPECT_EQ(summary.triangles, testing::ReadMeta(*db).triangle_count);
  const ParsedObj obj = ParseObj(path);
  ASSERT_TRUE(obj.ok) << obj.error;
  EXPECT_EQ(obj.faces.size(), summary.triangles + summary.portal_triangles);
  int rect_lights = 0;
  for (const std::string& c : obj.comments)
    rect_lights += c.rfind("# light ", 0) == 0 && c.find(" rect position ") != std::string::npos;
  EXPECT_EQ(rect_lights, 24);

  const auto mtl = ParseMtl(dir.Sub("lshape.mtl"));
  ASSERT_EQ(mtl.count("mirror"), 1u);
  const std::vector<std::string>& mirror = mtl.at("mirror");
  EXPECT_NE(std::find(mirror.begin(), mirror.end(), "Ks 0.9 0.9 0.9"), mirror.end());
  EXPECT_NE(std::find(mirror.begin(), mirror.end(), "illum 3"), mirror.end());
  int emissive = 0;
  for (const auto& [name, lines] : mtl) {
    for (const std::string& l : lines) emissive += l.rfind("Ke ", 0) == 0;
  }
  EXPECT_EQ(emissive, 24) << "one emissive panel per light";
  std::set<std::string> used;
  for (const ObjFace& f : obj.faces) used.insert(f.material);
  for (const std::string& m : used) EXPECT_EQ(mtl.count(m), 1u) << m;
}

TEST(Modeler, ObjExportOfAMissingRoomIsNotFound) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("box"));
  ASSERT_NE(db, nullptr);
  const std::string path = dir.Sub("none.obj");
  Status s = ExportObj(*db, path, 99u, nullptr);
  EXPECT_TRUE(s.IsNotFound()) << s.ToString();
  EXPECT_EQ(s.message(), "room 99 does not exist");
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Modeler, ObjExportReportsIoErrorsNamingTheFile) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("box"));
  ASSERT_NE(db, nullptr);
  const std::string path = dir.Sub("no-such-dir/box.obj");
  Status s = ExportObj(*db, path, std::nullopt, nullptr);
  EXPECT_EQ(s.code(), StatusCode::kIOError) << s.ToString();
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
}

}  // namespace
}  // namespace cellar
