// cellar import on small models written here: OBJ rooms by the room:/portal:/window: convention,
// an IFC file with two spaces, a door and a window, and the bad inputs.

#include "modeler/import_model.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "modeler/obj_export.h"
#include "schema/building_db.h"
#include "schema/room_stats.h"
#include "tests/modeler/building_test_util.h"
#include "tests/modeler/traced_building_util.h"
#include "tests/support/cellar_command.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

using testing::TraceAndCheck;

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// An OBJ writer: vertices by position, faces as given (z up: import with z_up).
struct Obj {
  std::ostringstream out;
  int vertices = 0;
  void Group(const std::string& name) { out << "g " << name << "\n"; }
  int V(double x, double y, double z) {
    out << "v " << x << " " << y << " " << z << "\n";
    return ++vertices;
  }
  void F(int a, int b, int c) { out << "f " << a << " " << b << " " << c << "\n"; }
  void Quad(int a, int b, int c, int d) { F(a, b, c), F(a, c, d); }
};

// The wall x = X of a 4 x 4 x 3 room, with the hole [1.5, 2.5] x [0.01, 2.1] left open: a frame
// of eight triangles joining the wall's corners to the hole's (no vertex on the wall's edges).
void FramedWall(Obj& o, double x) {
  const int c0 = o.V(x, 0, 0), c1 = o.V(x, 4, 0), c2 = o.V(x, 4, 3), c3 = o.V(x, 0, 3);
  const int h0 = o.V(x, 1.5, 0.01), h1 = o.V(x, 2.5, 0.01), h2 = o.V(x, 2.5, 2.1),
            h3 = o.V(x, 1.5, 2.1);
  const int c[4] = {c0, c1, c2, c3}, h[4] = {h0, h1, h2, h3};
  for (int k = 0; k < 4; ++k) o.Quad(c[k], c[(k + 1) % 4], h[(k + 1) % 4], h[k]);
}

// The box [x0, x0 + 4] x [0, 4] x [0, 3] without its walls at x = `open_x` and `open_x2` (drawn
// by FramedWall).
void BoxWithoutWall(Obj& o, double x0, double open_x, double open_x2 = -1) {
  const double x1 = x0 + 4;
  int p[8];
  for (int i = 0; i < 8; ++i) p[i] = o.V(i & 1 ? x1 : x0, i & 2 ? 4 : 0, i & 4 ? 3 : 0);
  o.Quad(p[0], p[1], p[3], p[2]);  // floor
  o.Quad(p[4], p[6], p[7], p[5]);  // ceiling
  o.Quad(p[0], p[4], p[5], p[1]);  // y = 0
  o.Quad(p[2], p[3], p[7], p[6]);  // y = 4
  if (open_x != x0 && open_x2 != x0) o.Quad(p[0], p[2], p[6], p[4]);
  if (open_x != x1 && open_x2 != x1) o.Quad(p[1], p[5], p[7], p[3]);
}

// Two rooms a = [0,4] x [0,4] x [0,3] and b = [4,8] x ..., joined by a door at x = 4; with
// `window`, room b's far wall (x = 8) has a window instead of being whole.
std::string TwoRoomsObj(bool window) {
  Obj o;
  o.Group("room:a");
  BoxWithoutWall(o, 0, 4);
  FramedWall(o, 4);
  o.Group("room:b");
  BoxWithoutWall(o, 4, 4, window ? 8 : -1);
  FramedWall(o, 4);
  if (window) FramedWall(o, 8);
  o.Group("portal:a:b");
  o.Quad(o.V(4, 1.5, 0.01), o.V(4, 2.5, 0.01), o.V(4, 2.5, 2.1), o.V(4, 1.5, 2.1));
  if (window) {
    o.Group("window:b");
    o.Quad(o.V(8, 1.5, 0.01), o.V(8, 2.5, 0.01), o.V(8, 2.5, 2.1), o.V(8, 1.5, 2.1));
  }
  o.Group("table");  // furniture of room b: a box
  int p[8];
  for (int i = 0; i < 8; ++i) {
    p[i] = o.V(i & 1 ? 6.5 : 5.5, i & 2 ? 2.5 : 1.5, i & 4 ? 0.75 : 0.05);
  }
  o.Quad(p[0], p[2], p[3], p[1]);
  o.Quad(p[4], p[5], p[7], p[6]);
  o.Quad(p[0], p[1], p[5], p[4]);
  o.Quad(p[2], p[6], p[7], p[3]);
  o.Quad(p[0], p[4], p[6], p[2]);
  o.Quad(p[1], p[3], p[7], p[5]);
  return o.out.str();
}

struct Imported {
  std::unique_ptr<BuildingDb> db;
  ImportSummary summary;
};

Imported Import(const TempDir& dir, const std::string& file, ImportOptions options) {
  Imported r;
  EXPECT_OK(BuildingDb::Create(dir.Sub("db"), BuildingOpenOptions(), &r.db));
  EXPECT_OK(ImportModel(file, options, r.db.get(), &r.summary));
  return r;
}

TEST(ImportModel, ObjTwoRoomsJoinedByADoorTraceWithoutLeaks) {
  TempDir dir;
  WriteFile(dir.Sub("two.obj"), TwoRoomsObj(false));
  // Every surface 0.5 (the table included), so the stored power has a known expectation.
  WriteFile(dir.Sub("materials.txt"),
            "floor = diffuse 0.5 0.5 0.5\nwall = diffuse 0.5 0.5 0.5\n"
            "ceiling = diffuse 0.5 0.5 0.5\ntable = diffuse 0.5 0.5 0.5\n"
            "DefaultMaterial = diffuse 0.5 0.5 0.5\n");
  ImportOptions options;
  options.z_up = true;
  options.materials_file = dir.Sub("materials.txt");
  Imported im = Import(dir, dir.Sub("two.obj"), options);
  ASSERT_NE(im.db, nullptr);
  EXPECT_EQ(im.summary.rooms_from, "room groups");
  EXPECT_EQ(im.summary.rooms, 2u);
  EXPECT_EQ(im.summary.portals, 1u);
  EXPECT_EQ(im.summary.lights, 2u);
  EXPECT_EQ(im.summary.furniture, 1u);
  EXPECT_TRUE(im.summary.problems.empty()) << im.summary.problems.front();
  ASSERT_OK(BuildingDb::Open(dir.Sub("db"), BuildingOpenOptions(), &im.db));
  EXPECT_EQ(im.db->meta().room_count, 2u);

  const RoomStats total = TraceAndCheck(*im.db, 20000);
  EXPECT_EQ(total.emitted_paths, 40000u);
  EXPECT_EQ(total.escaped_paths, 0u) << "a room of the import is not closed";
  EXPECT_EQ(total.exited_paths, 0u);
  EXPECT_GT(total.photons_out, 0u) << "no photon crossed the door";
  // Energy: with albedo 0.5 everywhere Russian roulette keeps each survivor's power, so a path
  // stores K impacts of P/N each, K geometric with mean 1 / (1 - 0.5) = 2 and variance 2: the
  // total is 2 P, less what the lights' panels end (albedo 0, a fraction f = 0.36 / 80 of each
  // room's surface: the mean becomes 1 / (1 - 0.5 (1 - f)), 0.45% below 2; bound below by 0.99),
  // with a relative standard deviation sqrt(2 / 40000) / 2 = 0.35%: 5 sigma is 1.8%.
  const double watts = 2 * 5.0;
  const double stored = total.stored_power[0];
  EXPECT_LT(stored, 2 * watts * (1 + 0.018));
  EXPECT_GT(stored, 2 * watts * (0.99 - 0.018));
}

TEST(ImportModel, ObjWindowCountsPhotonsOutApartFromLeaks) {
  TempDir dir;
  WriteFile(dir.Sub("two.obj"), TwoRoomsObj(true));
  ImportOptions options;
  options.z_up = true;
  Imported im = Import(dir, dir.Sub("two.obj"), options);
  ASSERT_NE(im.db, nullptr);
  EXPECT_EQ(im.summary.rooms, 2u);
  EXPECT_EQ(im.summary.windows, 1u);
  EXPECT_TRUE(im.summary.problems.empty()) << im.summary.problems.front();
  ASSERT_OK(BuildingDb::Open(dir.Sub("db"), BuildingOpenOptions(), &im.db));
  const RoomStats total = TraceAndCheck(*im.db, 20000);
  EXPECT_EQ(total.escaped_paths, 0u);
  // The window is 2.09 m^2 of room b's ~100 m^2: a few percent of its paths end there; far
  // more than zero whatever the albedos.
  EXPECT_GT(total.exited_paths, 100u);
}

TEST(ImportModel, OpenRoomIsReportedAndLeftOut) {
  TempDir dir;
  // A third room, a lone triangle after the two rooms' vertices: not closed.
  const std::string obj = TwoRoomsObj(false);
  int vertices = 0;
  std::istringstream lines(obj);
  for (std::string line; std::getline(lines, line);) vertices += line.rfind("v ", 0) == 0;
  WriteFile(dir.Sub("three.obj"),
            obj + "g room:c\nv 20 0 0\nv 21 0 0\nv 21 1 0\nf " + std::to_string(vertices + 1) +
                " " + std::to_string(vertices + 2) + " " + std::to_string(vertices + 3) + "\n");
  ImportOptions options;
  options.z_up = true;
  Imported im = Import(dir, dir.Sub("three.obj"), options);
  EXPECT_EQ(im.summary.rooms, 2u);
  ASSERT_EQ(im.summary.problems.size(), 1u);
  EXPECT_NE(im.summary.problems[0].find("room c: not closed: 3 open edges"), std::string::npos)
      << im.summary.problems[0];
}

// `cellar export --obj` of a generated building reads back as its rooms: two-rooms gives its two
// rooms and their door, closed (no leak), each room's surface triangles those it was generated
// with plus the ceiling light's panel.
TEST(ImportModel, ExportedObjReadsBackAsItsRooms) {
  TempDir dir;
  std::unique_ptr<BuildingDb> generated = GeneratedBuilding(dir.Sub("gen"), "two-rooms");
  ASSERT_NE(generated, nullptr);
  ObjExportSummary es;
  ASSERT_OK(ExportObj(*generated, dir.Sub("two.obj"), std::nullopt, &es));
  ImportOptions options;
  options.z_up = true;  // exported in Cellar's own axes
  Imported im = Import(dir, dir.Sub("two.obj"), options);
  EXPECT_EQ(im.summary.rooms_from, "room groups");
  EXPECT_EQ(im.summary.rooms, 2u);
  EXPECT_EQ(im.summary.portals, 1u);
  for (const std::string& p : im.summary.problems) ADD_FAILURE() << p;
  EXPECT_EQ(im.summary.triangles, es.triangles + 2 * 2);
  ASSERT_OK(BuildingDb::Open(dir.Sub("db"), BuildingOpenOptions(), &im.db));
  const RoomStats total = TraceAndCheck(*im.db, 20000);
  EXPECT_EQ(total.escaped_paths, 0u);
  EXPECT_GT(total.photons_out, 0u);
}

// A minimal IFC file: spaces A = [0,4] x [0,4] x [0,3] and B = [4.2,8.2] x ... (a wall 0.2 m
// thick between them), a door in that wall, a window in B's far wall (x = 8.2). Lengths in
// metres, z up (Assimp turns it y-up; the import turns it back). `schema` "IFC2X3" or "IFC4" (the
// door and window then carry IFC4's PredefinedType and operation or partitioning type); with
// `wall_and_table` (IFC4 only) also the wall between the spaces, voided by an IfcOpeningElement
// the door fills, and a table in B drawn as an IfcTriangulatedFaceSet (an IFC4 entity); with
// `millimetres` its lengths are in millimetres.
std::string TwoSpacesIfc(const std::string& schema = "IFC2X3", bool wall_and_table = false,
                         bool millimetres = false) {
  const bool ifc4 = schema == "IFC4";
  std::ostringstream s;
  s << "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition [CoordinationView]'),'2;1');\n"
       "FILE_NAME('two.ifc','2026-12-24T00:00:00',(''),(''),'','','');\n"
       "FILE_SCHEMA(('"
    << schema
    << "'));\nENDSEC;\nDATA;\n"
       "#1=IFCPERSON($,$,'',$,$,$,$,$);\n#2=IFCORGANIZATION($,'',$,$,$);\n"
       "#3=IFCPERSONANDORGANIZATION(#1,#2,$);\n"
       "#4=IFCAPPLICATION(#2,'1','cellar test','cellar');\n"
       "#5=IFCOWNERHISTORY(#3,#4,$,.ADDED.,$,$,$,0);\n"
    << (millimetres ? "#6=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);\n"
                    : "#6=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n")
    << "#7=IFCUNITASSIGNMENT((#6));\n"
       "#8=IFCCARTESIANPOINT((0.,0.,0.));\n#9=IFCDIRECTION((0.,0.,1.));\n"
       "#10=IFCDIRECTION((1.,0.,0.));\n#11=IFCAXIS2PLACEMENT3D(#8,#9,#10);\n"
       "#12=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05,#11,$);\n"
       "#13=IFCPROJECT('0000000000000000000001',#5,'p',$,$,$,$,(#12),#7);\n"
       "#14=IFCLOCALPLACEMENT($,#11);\n"
       "#15=IFCSITE('0000000000000000000002',#5,'site',$,$,#14,$,$,.ELEMENT.,$,$,$,$,$);\n"
       "#16=IFCBUILDING('0000000000000000000003',#5,'b',$,$,#14,$,$,.ELEMENT.,$,$,$);\n"
       "#17=IFCBUILDINGSTOREY('0000000000000000000004',#5,'Level 1',$,$,#14,$,$,.ELEMENT.,0.);\n"
       "#18=IFCRELAGGREGATES('0000000000000000000005',#5,$,$,#13,(#15));\n"
       "#19=IFCRELAGGREGATES('0000000000000000000006',#5,$,$,#15,(#16));\n"
       "#20=IFCRELAGGREGATES('0000000000000000000007',#5,$,$,#16,(#17));\n"
       "#21=IFCDIRECTION((0.,0.,1.));\n#22=IFCCARTESIANPOINT((0.,0.));\n"
       "#23=IFCAXIS2PLACEMENT2D(#22,$);\n";
  int id = 100;
  std::vector<int> spaces, elements;
  // A box [x0,x1] x [y0,y1] x [z0,z1] as an extruded rectangle; returns its product shape.
  auto num = [&](double v) {  // STEP reals carry a decimal point
    char b[32];
    std::snprintf(b, sizeof b, "%.4f", millimetres ? 1000 * v : v);
    return std::string(b);
  };
  auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1) {
    const int p = id++, a = id++, prof = id++, solid = id++, rep = id++, shape = id++;
    s << "#" << p << "=IFCCARTESIANPOINT((" << num((x0 + x1) / 2) << "," << num((y0 + y1) / 2)
      << "," << num(z0) << "));\n";
    s << "#" << a << "=IFCAXIS2PLACEMENT3D(#" << p << ",#9,#10);\n";
    s << "#" << prof << "=IFCRECTANGLEPROFILEDEF(.AREA.,$,#23," << num(x1 - x0) << ","
      << num(y1 - y0) << ");\n";
    s << "#" << solid << "=IFCEXTRUDEDAREASOLID(#" << prof << ",#" << a << ",#21," << num(z1 - z0)
      << ");\n";
    s << "#" << rep << "=IFCSHAPEREPRESENTATION(#12,'Body','SweptSolid',(#" << solid << "));\n";
    s << "#" << shape << "=IFCPRODUCTDEFINITIONSHAPE($,$,(#" << rep << "));\n";
    return shape;
  };
  auto guid = [&](int n) {
    std::string g = "1000000000000000000000";
    const std::string d = std::to_string(n);
    g.replace(g.size() - d.size(), d.size(), d);
    return g;
  };
  auto product = [&](const char* type, const char* name, int shape, const char* tail) {
    const int e = id++;
    s << "#" << e << "=" << type << "('" << guid(e) << "',#5,'" << name << "',$,$,#14,#" << shape
      << ",$" << tail << ");\n";
    return e;
  };
  spaces.push_back(product("IFCSPACE", "A", box(0, 0, 0, 4, 4, 3), ",.ELEMENT.,.INTERNAL.,$"));
  spaces.push_back(product("IFCSPACE", "B", box(4.2, 0, 0, 8.2, 4, 3), ",.ELEMENT.,.INTERNAL.,$"));
  elements.push_back(product("IFCDOOR", "D1", box(3.95, 1.5, 0, 4.25, 2.5, 2.1),
                             ifc4 ? ",2.1,1.,.DOOR.,.SINGLE_SWING_LEFT.,$" : ",2.1,1."));
  elements.push_back(product("IFCWINDOW", "W1", box(8.15, 1, 1, 8.45, 3, 2.2),
                             ifc4 ? ",1.2,2.,.WINDOW.,.SINGLE_PANEL.,$" : ",1.2,2."));
  if (wall_and_table) {
    const int wall = product("IFCWALL", "AB", box(4, 0, 0, 4.2, 4, 3), ",.STANDARD.");
    const int opening =
        product("IFCOPENINGELEMENT", "O1", box(3.95, 1.5, 0, 4.25, 2.5, 2.1), ",.OPENING.");
    const int voids = id++, fills = id++;
    s << "#" << voids << "=IFCRELVOIDSELEMENT('" << guid(voids) << "',#5,$,$,#" << wall << ",#"
      << opening << ");\n";
    s << "#" << fills << "=IFCRELFILLSELEMENT('" << guid(fills) << "',#5,$,$,#" << opening << ",#"
      << elements[0] << ");\n";
    // The table [5.5,6.5] x [1.5,2.5] x [0.05,0.75]: corner i at x = bit 0, y = bit 1, z = bit 2.
    const int points = id++, faces = id++, rep = id++, shape = id++;
    s << "#" << points << "=IFCCARTESIANPOINTLIST3D((";
    for (int i = 0; i < 8; ++i) {
      s << (i ? "," : "") << "(" << num(i & 1 ? 6.5 : 5.5) << "," << num(i & 2 ? 2.5 : 1.5) << ","
        << num(i & 4 ? 0.75 : 0.05) << ")";
    }
    s << "));\n#" << faces << "=IFCTRIANGULATEDFACESET(#" << points
      << ",$,.T.,((1,3,4),(1,4,2),(5,6,8),(5,8,7),(1,2,6),(1,6,5),(3,7,8),(3,8,4),(1,5,7),"
         "(1,7,3),(2,4,8),(2,8,6)),$);\n";
    s << "#" << rep << "=IFCSHAPEREPRESENTATION(#12,'Body','Tessellation',(#" << faces << "));\n";
    s << "#" << shape << "=IFCPRODUCTDEFINITIONSHAPE($,$,(#" << rep << "));\n";
    elements.push_back(wall);
    elements.push_back(product("IFCFURNITURE", "Table", shape, ",.TABLE."));
  }
  const int r1 = id++, r2 = id++;
  s << "#" << r1 << "=IFCRELAGGREGATES('" << guid(r1) << "',#5,$,$,#17,(#" << spaces[0] << ",#"
    << spaces[1] << "));\n";
  s << "#" << r2 << "=IFCRELCONTAINEDINSPATIALSTRUCTURE('" << guid(r2) << "',#5,$,$,(";
  for (size_t i = 0; i < elements.size(); ++i) s << (i ? ",#" : "#") << elements[i];
  s << "),#17);\n";
  s << "ENDSEC;\nEND-ISO-10303-21;\n";
  return s.str();
}

TEST(ImportModel, IfcSpacesBecomeRoomsDoorAPortalWindowAnOpening) {
  TempDir dir;
  WriteFile(dir.Sub("two.ifc"), TwoSpacesIfc());
  Imported im = Import(dir, dir.Sub("two.ifc"), ImportOptions());
  ASSERT_NE(im.db, nullptr);
  EXPECT_EQ(im.summary.rooms_from, "IfcSpace");
  EXPECT_EQ(im.summary.rooms, 2u);
  EXPECT_EQ(im.summary.portals, 1u);
  EXPECT_EQ(im.summary.windows, 1u);
  EXPECT_EQ(im.summary.floors, 1u);
  for (const std::string& p : im.summary.problems) ADD_FAILURE() << p;
  ASSERT_OK(BuildingDb::Open(dir.Sub("db"), BuildingOpenOptions(), &im.db));
  const RoomStats total = TraceAndCheck(*im.db, 20000);
  EXPECT_EQ(total.escaped_paths, 0u);
  EXPECT_GT(total.photons_out, 0u);
  EXPECT_GT(total.exited_paths, 100u);
}

TEST(ImportModel, IfcDoorsClosedGiveNoPortal) {
  TempDir dir;
  WriteFile(dir.Sub("two.ifc"), TwoSpacesIfc());
  ImportOptions options;
  options.doors_open = false;
  Imported im = Import(dir, dir.Sub("two.ifc"), options);
  EXPECT_EQ(im.summary.rooms, 2u);
  EXPECT_EQ(im.summary.portals, 0u);
  EXPECT_EQ(im.summary.windows, 1u);
}

// IFC4 goes through IFC++: the same two spaces, door and window as the 2x3 file, with the wall
// the door's IfcOpeningElement voids and an IfcTriangulatedFaceSet table.
TEST(ImportModel, Ifc4SpacesBecomeRoomsThroughIfcPlusPlus) {
  TempDir dir;
  WriteFile(dir.Sub("two4.ifc"), TwoSpacesIfc("IFC4", /*wall_and_table=*/true));
  Imported im = Import(dir, dir.Sub("two4.ifc"), ImportOptions());
  ASSERT_NE(im.db, nullptr);
  EXPECT_EQ(im.summary.rooms_from, "IfcSpace");
  EXPECT_EQ(im.summary.rooms, 2u);
  EXPECT_EQ(im.summary.portals, 1u);
  EXPECT_EQ(im.summary.windows, 1u);
  EXPECT_EQ(im.summary.outer_doors, 0u);
  EXPECT_EQ(im.summary.floors, 1u);
  EXPECT_EQ(im.summary.furniture, 1u) << "the IfcTriangulatedFaceSet table";
  // The one line: the opening, subtracted from the wall, is not used (its door is).
  for (const std::string& p : im.summary.problems) std::printf("problem: %s\n", p.c_str());
  ASSERT_EQ(im.summary.problems.size(), 1u);
  EXPECT_NE(
      im.summary.problems[0].find("1 IfcOpeningElement: subtracted from their walls by IFC++"),
      std::string::npos)
      << im.summary.problems[0];
  ASSERT_OK(BuildingDb::Open(dir.Sub("db"), BuildingOpenOptions(), &im.db));
  EXPECT_NE(testing::ReadMeta(*im.db).generator_params.find("\"reader\":\"IFC++\""),
            std::string::npos);
  const RoomStats total = TraceAndCheck(*im.db, 20000);
  EXPECT_EQ(total.emitted_paths, 40000u);
  EXPECT_EQ(total.escaped_paths, 0u) << "a room of the import is not closed";
  EXPECT_GT(total.photons_out, 0u) << "no photon crossed the door";
  // The window is 2.4 m^2 of room B's ~100 m^2 (about 2.4% of each bounce there ends in it): far
  // more than 100 of B's 20,000 paths leave by it whatever the albedos.
  EXPECT_GT(total.exited_paths, 100u);
}

// An entity IFC++ cannot read (an IfcFurniture with a parameter too many) is one problem line
// naming it; the rest of the file is imported.
TEST(ImportModel, Ifc4EntityIfcPlusPlusCannotReadIsReportedTheRestImported) {
  TempDir dir;
  std::string ifc = TwoSpacesIfc("IFC4");
  ifc.insert(ifc.rfind("ENDSEC;"),
             "#999=IFCFURNITURE('1000000000000000000999',#5,'Bad',$,$,#14,$,$,$,.TABLE.);\n");
  WriteFile(dir.Sub("bad4.ifc"), ifc);
  Imported im = Import(dir, dir.Sub("bad4.ifc"), ImportOptions());
  EXPECT_EQ(im.summary.rooms, 2u);
  EXPECT_EQ(im.summary.portals, 1u);
  EXPECT_EQ(im.summary.windows, 1u);
  ASSERT_EQ(im.summary.problems.size(), 1u);
  EXPECT_NE(im.summary.problems[0].find("IFC++: "), std::string::npos) << im.summary.problems[0];
  EXPECT_NE(im.summary.problems[0].find("#999=IfcFurniture"), std::string::npos)
      << im.summary.problems[0];
}

// What a room is, reader aside: its name, floor, the area of its surface by material kind and of
// its portals by the room they lead to.
struct RoomShape {
  std::string name;
  uint32_t floor = 0;
  double surface = 0, outside = 0;
  std::map<std::string, double> portal_area;
};

std::vector<RoomShape> RoomShapes(BuildingDb& db) {
  const std::vector<Room> rooms = testing::ReadRooms(db);
  std::vector<RoomShape> shapes;
  for (const Room& r : rooms) {
    RoomShape s;
    s.name = r.name;
    s.floor = r.floor;
    for (uint32_t t = 0; t < r.triangles.size(); ++t) {
      const Vec3d a = testing::WorldVertex(r, t, 0), b = testing::WorldVertex(r, t, 1),
                  c = testing::WorldVertex(r, t, 2);
      const Vec3d ab = b - a, ac = c - a;
      const Vec3d n(ab.y * ac.z - ab.z * ac.y, ab.z * ac.x - ab.x * ac.z,
                    ab.x * ac.y - ab.y * ac.x);
      const double area = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z) / 2;
      const int portal = r.PortalOfTriangle(t);
      if (portal >= 0) {
        s.portal_area[rooms[r.portals[size_t(portal)].neighbour].name] += area;
      } else if (r.materials[r.triangle_material[t]].kind == MaterialKind::kOutside) {
        s.outside += area;
      } else {
        s.surface += area;
      }
    }
    shapes.push_back(s);
  }
  return shapes;
}

// The building in IFC 2x3 through Assimp, and in IFC4 (in metres and in millimetres) and in IFC
// 2x3 through IFC++, gives the same rooms, portals and windows. Vertices are stored as floats about
// each room's origin: at most 8.2 m from it, each is off by half an ulp of 8 m (4.8e-7 m) per
// coordinate in either import, which moves a triangle's area by at most its perimeter (under 25 m
// here) times that, 1.2e-5 m^2; a room has under 80 triangles: 1e-3 m^2 bounds the difference of
// any sum of them.
TEST(ImportModel, IfcTwoByThreeAndIfc4GiveTheSameRooms) {
  constexpr double kArea = 1e-3;
  TempDir dir;
  WriteFile(dir.Sub("two.ifc"), TwoSpacesIfc("IFC2X3"));
  WriteFile(dir.Sub("two4.ifc"), TwoSpacesIfc("IFC4"));
  WriteFile(dir.Sub("two4mm.ifc"), TwoSpacesIfc("IFC4", false, /*millimetres=*/true));
  std::vector<std::vector<RoomShape>> imports;
  for (const auto& [file, reader] : {std::pair{"two.ifc", "auto"},
                                     {"two4.ifc", "auto"},
                                     {"two4mm.ifc", "auto"},
                                     {"two.ifc", "ifcplusplus"}}) {
    TempDir sub;
    ImportOptions options;
    options.ifc_reader = reader;
    std::unique_ptr<BuildingDb> db;
    ImportSummary summary;
    ASSERT_OK(BuildingDb::Create(sub.Sub("db"), BuildingOpenOptions(), &db));
    ASSERT_OK(ImportModel(dir.Sub(file), options, db.get(), &summary));
    EXPECT_EQ(summary.rooms, 2u) << file << " " << reader;
    EXPECT_EQ(summary.portals, 1u) << file << " " << reader;
    EXPECT_EQ(summary.windows, 1u) << file << " " << reader;
    for (const std::string& p : summary.problems) {
      ADD_FAILURE() << file << " " << reader << ": " << p;
    }
    db.reset();
    ASSERT_OK(BuildingDb::Open(sub.Sub("db"), BuildingOpenOptions(), &db));
    const BuildingMeta meta = testing::ReadMeta(*db);
    // In metres whatever the file's unit (stored as floats: within 1e-6 of 8.2 m).
    EXPECT_NEAR(meta.bounds_hi.x, 8.2, 1e-5) << file << " " << reader;
    imports.push_back(RoomShapes(*db));
  }
  const std::vector<RoomShape>& assimp = imports[0];
  ASSERT_EQ(assimp.size(), 2u);
  // The wall between A and B takes the door's 1.0 x 2.1 m; B's far wall the window's 2.0 x 1.2 m.
  EXPECT_NEAR(assimp[0].portal_area.at("B"), 2.1, kArea);
  EXPECT_NEAR(assimp[1].outside, 2.4, kArea);
  for (size_t i = 1; i < imports.size(); ++i) {
    ASSERT_EQ(imports[i].size(), assimp.size()) << i;
    for (size_t r = 0; r < assimp.size(); ++r) {
      const RoomShape &a = assimp[r], &b = imports[i][r];
      EXPECT_EQ(b.name, a.name) << i;
      EXPECT_EQ(b.floor, a.floor) << i;
      EXPECT_NEAR(b.surface, a.surface, kArea) << i << " room " << a.name;
      EXPECT_NEAR(b.outside, a.outside, kArea) << i << " room " << a.name;
      ASSERT_EQ(b.portal_area.size(), a.portal_area.size()) << i << " room " << a.name;
      for (const auto& [to, area] : a.portal_area) {
        ASSERT_TRUE(b.portal_area.count(to)) << i << " room " << a.name << " to " << to;
        EXPECT_NEAR(b.portal_area.at(to), area, kArea) << i << " room " << a.name << " to " << to;
      }
    }
  }
}

// The command line: one line naming the problem, exit 1, nothing at DB.
void ExpectRefused(const TempDir& dir, const std::string& args, const std::string& needle) {
  const CommandResult r = RunCellar(dir.path(), "import " + args + " " + dir.Sub("out"));
  ExpectOneLineError(r, needle, args);
  EXPECT_EQ(r.exit_code, 1);
  struct stat st;
  EXPECT_NE(::stat(dir.Sub("out").c_str(), &st), 0) << args << ": left a database";
  EXPECT_NE(::stat(dir.Sub(".out.importing").c_str(), &st), 0) << args << ": left its staging";
}

TEST(ImportCommand, BadInputsGiveOneLineAndNoDatabase) {
  TempDir dir;
  WriteFile(dir.Sub("notes.obj"), "this is not a model\n");
  ExpectRefused(dir, dir.Sub("notes.obj"), "notes.obj");
  WriteFile(dir.Sub("words.txt"), "hello\n");
  ExpectRefused(dir, dir.Sub("words.txt"), "not a model Cellar can read");
  const std::string ifc = TwoSpacesIfc();
  WriteFile(dir.Sub("cut.ifc"), ifc.substr(0, ifc.size() / 2));
  ExpectRefused(dir, dir.Sub("cut.ifc"), "cut.ifc");
  const std::string ifc4 = TwoSpacesIfc("IFC4", /*wall_and_table=*/true);
  WriteFile(dir.Sub("cut4.ifc"), ifc4.substr(0, ifc4.size() / 2));
  ExpectRefused(dir, dir.Sub("cut4.ifc"),
                "cut4.ifc: not a model Cellar can read (cut short: it does not end with "
                "END-ISO-10303-21;)");
  WriteFile(dir.Sub("words4.ifc"),
            "ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('IFC4'));\nENDSEC;\n"
            "DATA;\nhello\nENDSEC;\nEND-ISO-10303-21;\n");
  ExpectRefused(dir, dir.Sub("words4.ifc"), "words4.ifc: not a model Cellar can read");
  WriteFile(dir.Sub("quad.obj"), "g room:q\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
  ExpectRefused(dir, dir.Sub("quad.obj"), "no closed room");
  WriteFile(dir.Sub("two.obj"), TwoRoomsObj(false));
  WriteFile(dir.Sub("m.txt"), "marble = diffuse 0.5 0.5 0.5\n");
  ExpectRefused(dir, dir.Sub("two.obj") + " --z-up --materials " + dir.Sub("m.txt"),
                "m.txt:1: 'marble' names no material");
  ExpectRefused(dir, dir.Sub("missing.ifc"), "missing.ifc: cannot read");
}

TEST(ImportCommand, ImportsAndReportsOnTheCommandLine) {
  TempDir dir;
  WriteFile(dir.Sub("two.ifc"), TwoSpacesIfc());
  const CommandResult r =
      RunCellar(dir.path(), "import " + dir.Sub("two.ifc") + " " + dir.Sub("db"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 rooms, 1 portals, 1 windows, 0 outer doors"), std::string::npos) << r.out;
  // IFC4, through IFC++: the same building, the one line on the opening IFC++ subtracted.
  WriteFile(dir.Sub("two4.ifc"), TwoSpacesIfc("IFC4", /*wall_and_table=*/true));
  const CommandResult r4 =
      RunCellar(dir.path(), "import " + dir.Sub("two4.ifc") + " " + dir.Sub("db4"));
  EXPECT_EQ(r4.exit_code, 0) << r4.err;
  EXPECT_NE(r4.out.find("2 rooms, 1 portals, 1 windows, 0 outer doors"), std::string::npos)
      << r4.out;
  EXPECT_NE(r4.err.find("import: 1 IfcOpeningElement: subtracted from their walls by IFC++"),
            std::string::npos)
      << r4.err;
  // A reader the command does not know is a usage error.
  const CommandResult bad = RunCellar(
      dir.path(), "import " + dir.Sub("two4.ifc") + " --ifc-reader ifcopenshell " + dir.Sub("db5"));
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
}

TEST(ImportCommand, LuminairesReplaceTheCeilingLights) {
  // One 3,600 lm luminaire under each room's ceiling: both placed, the ceiling lights gone, the
  // building's flux the schedule's; a luminaire outside both rooms refuses the whole import.
  TempDir dir;
  WriteFile(dir.Sub("two.obj"), TwoRoomsObj(false));
  WriteFile(dir.Sub("s.json"),
            R"({"luminaires": [{"name": "a", "position": [2, 2, 2.9], "lumens": 3600, "cct": 4000},
                {"name": "b", "position": [6, 2, 2.9], "lumens": 3600, "cct": 4000}]})");
  CommandResult r = RunCellar(dir.path(), "import " + dir.Sub("two.obj") + " --z-up --luminaires " +
                                              dir.Sub("s.json") + " " + dir.Sub("db"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("luminaires: 2 placed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 lights from the schedule"), std::string::npos) << r.out;
  r = RunCellar(dir.path(), "info --json " + dir.Sub("db"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["lights"], 2);
  EXPECT_NEAR(info["luminous_flux_lm"].get<double>(), 7200, 7200 * 1e-5);
  WriteFile(dir.Sub("out.json"),
            R"({"luminaires": [{"name": "roof", "position": [2, 2, 9], "lumens": 100}]})");
  ExpectRefused(dir, dir.Sub("two.obj") + " --z-up --luminaires " + dir.Sub("out.json"),
                "luminaire 'roof' at");
}

}  // namespace
}  // namespace cellar
