// Rooms found in models that name none (ImportModel's case 3, modeler/find_rooms.h): solid walls,
// slabs, a door and a window written here as OBJ boxes; a lone box; a model that closes nothing.

#include "modeler/find_rooms.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "modeler/import_model.h"
#include "schema/building_db.h"
#include "schema/room_stats.h"
#include "tests/modeler/building_test_util.h"
#include "tests/modeler/traced_building_util.h"
#include "tests/support/cellar_command.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

using testing::TraceAndCheck;

constexpr double kCell = 0.05;

// Solid boxes as OBJ (z up), each its own group, faces outward.
struct Boxes {
  std::ostringstream out;
  int vertices = 0, groups = 0;
  double turn = 0;  // radians about the z axis, applied to every box
  void Box(double x0, double x1, double y0, double y1, double z0, double z1) {
    out << "g solid" << groups++ << "\n";
    out.precision(17);
    for (int i = 0; i < 8; ++i) {
      const double x = i & 1 ? x1 : x0, y = i & 2 ? y1 : y0;
      out << "v " << std::cos(turn) * x - std::sin(turn) * y << " "
          << std::sin(turn) * x + std::cos(turn) * y << " " << (i & 4 ? z1 : z0) << "\n";
    }
    const int b = vertices + 1;
    vertices += 8;
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                         {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : q) {
      out << "f " << b + f[0] << " " << b + f[1] << " " << b + f[2] << "\n";
      out << "f " << b + f[0] << " " << b + f[2] << " " << b + f[3] << "\n";
    }
  }
  // One rectangle of two triangles, in a group of its own.
  void Quad(Vec3d a, Vec3d b, Vec3d c, Vec3d d) {
    out << "g surface" << groups++ << "\n";
    for (const Vec3d& p : {a, b, c, d}) out << "v " << p.x << " " << p.y << " " << p.z << "\n";
    const int v = vertices + 1;
    vertices += 4;
    out << "f " << v << " " << v + 1 << " " << v + 2 << "\nf " << v << " " << v + 2 << " " << v + 3
        << "\n";
  }
};

// Rooms a = [0, 4] x [0, 4] and b = [4.2, 8.2] x [0, 4], 2.8 m clear: 20 cm walls, slabs under
// and over, a door 1 x 2.1 m in the wall between them at y in [1.5, 2.5], a window 1 x 1.2 m (sill
// 0.9) in b's east wall, and a table (a box 0.1 to 0.75 m high) in b. No names.
std::string TwoRoomsOfWalls(double turn = 0) {
  Boxes m;
  m.turn = turn;
  m.Box(-0.2, 8.4, -0.2, 4.2, -0.2, 0);   // floor slab
  m.Box(-0.2, 8.4, -0.2, 4.2, 2.8, 3.0);  // roof slab
  m.Box(-0.2, 8.4, -0.2, 0, 0, 2.8);      // south wall
  m.Box(-0.2, 8.4, 4, 4.2, 0, 2.8);       // north wall
  m.Box(-0.2, 0, 0, 4, 0, 2.8);           // west wall
  m.Box(4, 4.2, 0, 1.5, 0, 2.8);          // middle wall, the door at y in [1.5, 2.5]
  m.Box(4, 4.2, 2.5, 4, 0, 2.8);
  m.Box(4, 4.2, 1.5, 2.5, 2.1, 2.8);  // the door's lintel
  m.Box(8.2, 8.4, 0, 1.5, 0, 2.8);    // east wall, the window at y in [1.5, 2.5]
  m.Box(8.2, 8.4, 2.5, 4, 0, 2.8);
  m.Box(8.2, 8.4, 1.5, 2.5, 0, 0.9);     // under the window
  m.Box(8.2, 8.4, 1.5, 2.5, 2.1, 2.8);   // over it
  m.Box(5.5, 6.5, 1.5, 2.5, 0.1, 0.75);  // the table
  return m.out.str();
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(FindRooms, TwoRoomsADoorAndAWindowFoundAndTracedWithoutLeaks) {
  TempDir dir;
  WriteFile(dir.Sub("walls.obj"), TwoRoomsOfWalls());
  ImportOptions options;
  options.z_up = true;
  options.cell = kCell;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), BuildingOpenOptions(), &db));
  ImportSummary summary;
  ASSERT_OK(ImportModel(dir.Sub("walls.obj"), options, db.get(), &summary));
  EXPECT_EQ(summary.rooms_from, "found");
  EXPECT_EQ(summary.rooms, 2u);
  EXPECT_EQ(summary.portals, 1u);
  EXPECT_EQ(summary.windows, 1u);
  EXPECT_EQ(summary.outer_doors, 0u);
  EXPECT_EQ(summary.floors, 1u);
  EXPECT_EQ(summary.furniture, 1u) << "the table, and no wall or slab";
  EXPECT_TRUE(summary.problems.empty()) << summary.problems.front();
  ASSERT_EQ(summary.found.size(), 1u);
  EXPECT_NE(summary.found[0].find("2 rooms"), std::string::npos) << summary.found[0];
  db.reset();

  // The areas: a face of the model takes the cells it passes through, so each side of a 4 x 4 m
  // room moves in by less than a cell: the area is 16 m^2 less at most perimeter x cell.
  FoundBuilding found;
  {
    std::vector<Vec3d> corners;
    std::ifstream in(dir.Sub("walls.obj"));
    std::vector<Vec3d> v;
    for (std::string line; std::getline(in, line);) {
      std::istringstream w(line);
      std::string tag;
      w >> tag;
      if (tag == "v") {
        Vec3d p;
        w >> p.x >> p.y >> p.z;
        v.push_back(p);
      } else if (tag == "f") {
        int a, b, c;
        w >> a >> b >> c;
        corners.push_back(v[a - 1]), corners.push_back(v[b - 1]), corners.push_back(v[c - 1]);
      }
    }
    FindRooms(corners, std::vector<FindPart>(corners.size() / 3, FindPart::kStructure), kCell,
              &found);
  }
  ASSERT_EQ(found.rooms.size(), 2u);
  for (const FoundRoom& r : found.rooms) {
    EXPECT_LE(r.area, 16.0 + 1e-9) << r.name;
    EXPECT_GE(r.area, 16.0 - 16 * kCell) << r.name;
    // Floor and ceiling: the slabs' faces, hit by vertical rays exactly.
    EXPECT_DOUBLE_EQ(r.lo.z, 0.0) << r.name;
    EXPECT_DOUBLE_EQ(r.hi.z, 2.8) << r.name;
  }
  // Room b (the second, east of a) holds the table's 12 triangles, a none.
  EXPECT_EQ(found.rooms[0].furniture.size(), 0u);
  EXPECT_EQ(found.rooms[1].furniture.size(), 12u);
  EXPECT_EQ(found.doors, 1u);
  EXPECT_EQ(found.windows, 1u);

  ASSERT_OK(BuildingDb::Open(dir.Sub("db"), BuildingOpenOptions(), &db));
  EXPECT_EQ(db->meta().room_count, 2u);
  const RoomStats total = TraceAndCheck(*db, 20000);
  EXPECT_EQ(total.emitted_paths, 40000u);
  EXPECT_EQ(total.escaped_paths, 0u) << "a found room is not closed";
  EXPECT_GT(total.photons_out, 0u) << "no photon crossed the door";
  // The window is 1.2 m^2 of room b's ~75 m^2 of surface: about 1.6% of a bounce's photons end
  // there, hundreds of the 40,000 paths; far more than 100 whatever the albedos.
  EXPECT_GT(total.exited_paths, 100u);
}

TEST(FindRooms, APlanTurnedOffTheAxesGivesTheSameRoomsWithoutLeaks) {
  // The grid turns with the walls: at 30 and 7 degrees the same two rooms, door and window as
  // on the axes, closed (no path escapes) and crossed by photons both ways.
  for (double degrees : {30.0, 7.0}) {
    TempDir dir;
    WriteFile(dir.Sub("walls.obj"), TwoRoomsOfWalls(degrees * M_PI / 180));
    ImportOptions options;
    options.z_up = true;
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(BuildingDb::Create(dir.Sub("db"), BuildingOpenOptions(), &db));
    ImportSummary summary;
    ASSERT_OK(ImportModel(dir.Sub("walls.obj"), options, db.get(), &summary));
    EXPECT_EQ(summary.rooms, 2u) << degrees;
    EXPECT_EQ(summary.portals, 1u) << degrees;
    EXPECT_EQ(summary.windows, 1u) << degrees;
    EXPECT_EQ(summary.furniture, 1u) << degrees;
    db.reset();
    ASSERT_OK(BuildingDb::Open(dir.Sub("db"), BuildingOpenOptions(), &db));
    const RoomStats total = TraceAndCheck(*db, 10000);
    EXPECT_EQ(total.escaped_paths, 0u) << degrees;
    EXPECT_GT(total.photons_out, 0u) << degrees;
    EXPECT_GT(total.exited_paths, 50u) << degrees;  // about 2% of 20,000 paths, as above
  }
}

TEST(FindRooms, DoorsClosedGiveNoPortal) {
  TempDir dir;
  WriteFile(dir.Sub("walls.obj"), TwoRoomsOfWalls());
  ImportOptions options;
  options.z_up = true;
  options.doors_open = false;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), BuildingOpenOptions(), &db));
  ImportSummary summary;
  ASSERT_OK(ImportModel(dir.Sub("walls.obj"), options, db.get(), &summary));
  EXPECT_EQ(summary.rooms, 2u);
  EXPECT_EQ(summary.portals, 0u);
  EXPECT_EQ(summary.windows, 1u);
  EXPECT_TRUE(summary.problems.empty()) << summary.problems.front();
}

TEST(FindRooms, ALoneClosedBoxIsOneRoom) {
  TempDir dir;
  Boxes m;
  m.Box(0, 4, 0, 3, 0, 2.5);  // thin surfaces: the box's faces are the room's
  WriteFile(dir.Sub("box.obj"), m.out.str());
  ImportOptions options;
  options.z_up = true;
  options.rooms = "find";
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), BuildingOpenOptions(), &db));
  ImportSummary summary;
  ASSERT_OK(ImportModel(dir.Sub("box.obj"), options, db.get(), &summary));
  EXPECT_EQ(summary.rooms_from, "found");
  EXPECT_EQ(summary.rooms, 1u);
  EXPECT_EQ(summary.portals + summary.windows + summary.outer_doors, 0u);
  EXPECT_TRUE(summary.problems.empty()) << summary.problems.front();
}

TEST(FindRooms, AModelThatClosesNothingIsOneLineError) {
  TempDir dir;
  Boxes m;
  // A floor and two walls, surfaces: nothing enclosed, nothing over the floor.
  m.Quad({0, 0, 0}, {4, 0, 0}, {4, 3, 0}, {0, 3, 0});
  m.Quad({0, 0, 0}, {4, 0, 0}, {4, 0, 2.5}, {0, 0, 2.5});
  m.Quad({0, 0, 0}, {0, 3, 0}, {0, 3, 2.5}, {0, 0, 2.5});
  WriteFile(dir.Sub("open.obj"), m.out.str());
  CommandResult r = RunCellar(
      dir.path(), "import --z-up --rooms find " + dir.Sub("open.obj") + " " + dir.Sub("out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("open.obj: no room found"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  // Without --rooms find the whole model is tried as one room, and refused as not closed.
  r = RunCellar(dir.path(), "import --z-up " + dir.Sub("open.obj") + " " + dir.Sub("out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no closed room"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  struct stat st;
  EXPECT_NE(::stat(dir.Sub("out").c_str(), &st), 0);
}

TEST(FindRooms, CommandPrintsWhatItFound) {
  TempDir dir;
  WriteFile(dir.Sub("walls.obj"), TwoRoomsOfWalls());
  const CommandResult r =
      RunCellar(dir.path(), "import --z-up " + dir.Sub("walls.obj") + " " + dir.Sub("db"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("found: S0 at 0.00 m, clear 2.80 m: 2 rooms"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(rooms from found): 2 rooms, 1 portals, 1 windows"), std::string::npos)
      << r.out;
}

}  // namespace
}  // namespace cellar
