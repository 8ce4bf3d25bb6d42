// IES LM-63 files (modeler/ies.h) and luminaire schedules (modeler/luminaires.h): the symmetric
// variants expanded to the full circle, the factors applied, every malformed file refused in one
// line naming the file and the line; schedules parsed, converted to RGB watts and placed in the
// rooms that contain them.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "base/math.h"
#include "modeler/ies.h"
#include "modeler/luminaires.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

constexpr double kDeg = kPi / 180;

IesPhotometry Parse(const std::string& text) {
  IesPhotometry p;
  Status s = ParseIes(text, "t.ies", &p);
  EXPECT_OK(s);
  return p;
}

// One line, InvalidArgument, naming the file and `line`, containing `what`.
void ExpectIesError(const std::string& text, int line, const std::string& what) {
  IesPhotometry p;
  Status s = ParseIes(text, "t.ies", &p);
  ASSERT_FALSE(s.ok()) << text;
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("t.ies:" + std::to_string(line) + ":"), std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
}

const char* kHeader = "IESNA:LM-63-1995\n[TEST] x\nTILT=NONE\n";

TEST(Ies, RotationalSymmetryIsEveryPlane) {
  // 1995: a ballast-lamp factor of 0.8, a multiplier of 2, a ballast factor of 0.9.
  IesPhotometry p = Parse(std::string(kHeader) +
                          "1 1000 2 3 1 1 2 0.5 0.5 0\n0.9 0.8 20\n0 45 90\n0\n100 80 10\n");
  EXPECT_EQ(p.format, "LM-63-1995");
  const double f = 2 * 0.9 * 0.8;
  for (double phi : {0.0, 123.0, 250.0, 360.0}) {
    EXPECT_FLOAT_EQ(p.table->IntensityAt(0, phi), float(100 * f));
    EXPECT_FLOAT_EQ(p.table->IntensityAt(45, phi), float(80 * f));
    EXPECT_FLOAT_EQ(p.table->IntensityAt(90, phi), float(10 * f));
  }
  EXPECT_EQ(p.table->IntensityAt(91, 0), 0);
  // Linear in cos theta between the angles: each cell's flux is 2 pi d(cos) (Ia + Ib) / 2.
  auto cell = [](double a, double b, double ia, double ib) {
    return 2 * kPi * (std::cos(a * kDeg) - std::cos(b * kDeg)) * (ia + ib) / 2;
  };
  // The table holds floats: each value rounded to 6e-8 relative.
  EXPECT_NEAR(p.table->total(), f * (cell(0, 45, 100, 80) + cell(45, 90, 80, 10)),
              1e-7 * p.table->total());
}

TEST(Ies, QuadrantBilateralAndFullTablesCoverTheCircle) {
  // 2002, 0-90: C120 is C60's mirror, C200 is C20's, C300 is C60's.
  IesPhotometry q = Parse(
      "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 3 1 2 0 0 0\n1 1 10\n0 90\n0 60 90\n"
      "50 5\n50 6\n50 7\n");
  EXPECT_EQ(q.format, "LM-63-2002");
  EXPECT_FLOAT_EQ(q.table->IntensityAt(90, 120), 6);
  EXPECT_FLOAT_EQ(q.table->IntensityAt(90, 90), 7);
  EXPECT_FLOAT_EQ(q.table->IntensityAt(90, 200), 5 + (6 - 5) * 20 / 60.0f);
  EXPECT_FLOAT_EQ(q.table->IntensityAt(90, 300), 6);
  EXPECT_FLOAT_EQ(q.table->IntensityAt(90, 270), 7);
  // 0-180: C240 is C120's mirror.
  IesPhotometry b = Parse(
      "IESNA91\nTILT=NONE\n1 -1 1 2 3 1 2 0 0 0\n1 1 10\n0 90\n0 120 180\n50 5\n50 6\n50 8\n");
  EXPECT_EQ(b.format, "LM-63-1991");
  EXPECT_FLOAT_EQ(b.table->IntensityAt(90, 240), 6);
  EXPECT_FLOAT_EQ(b.table->IntensityAt(90, 180), 8);
  // 0-360, and a full table ending at 270 that wraps to its C0 plane; commas and CRLF allowed;
  // no header line (1986).
  IesPhotometry f = Parse(
      "TILT=NONE\r\n1,-1,1,2,4,1,2,0,0,0\r\n1 1 10\r\n0 90\r\n0 90 180 270\r\n"
      "50 5 50 6 50 7 50 8\r\n");
  EXPECT_EQ(f.format, "LM-63-1986");
  EXPECT_FLOAT_EQ(f.table->IntensityAt(90, 270), 8);
  EXPECT_FLOAT_EQ(f.table->IntensityAt(90, 315), 6.5f);
  EXPECT_FLOAT_EQ(f.table->IntensityAt(90, 360), 5);
  IesPhotometry g = Parse(
      "TILT=NONE\n1 -1 1 2 3 1 2 0 0 0\n1 1 10\n90 180\n0 180 360\n5 1 6 2 5 1\n");
  EXPECT_FLOAT_EQ(g.table->IntensityAt(45, 0), 0);  // an uplight: nothing below 90
  // Linear in cos theta: at 135 degrees, cos = -0.707 of the way from 90 (6) to 180 (2).
  EXPECT_NEAR(g.table->IntensityAt(135, 180), 6 - 4 * std::sqrt(0.5), 1e-5);
}

TEST(Ies, MalformedFilesAreOneLineErrorsNamingFileAndLine) {
  const std::string h = kHeader;  // TILT on line 3
  ExpectIesError("IESNA:LM-63-1995\n[TEST] x\n1 2 3\n", 3, "no TILT= line");
  ExpectIesError("IESNA:LM-63-1995\nTILT=INCLUDE\n1\n", 2, "TILT=INCLUDE is not supported");
  ExpectIesError("IESNA:LM-63-1995\nTILT=lamp.tlt\n", 2, "TILT=lamp.tlt is not supported");
  ExpectIesError("IESNA:LM-63-2019\nTILT=NONE\n", 1, "unknown format");
  ExpectIesError(h + "1 1000 1 2 1 2 2 0 0 0\n1 1 10\n0 90\n0\n5 5\n", 4,
                 "photometric type 2 is not supported");
  ExpectIesError(h + "1 1000 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n5\n", 8,
                 "file ends before every candela value");
  ExpectIesError(h + "1 1000 1 2 1 1 2 0 0 0\n1 1 10\n0 9O\n0\n5 5\n", 6, "'9O' is not a number");
  ExpectIesError(h + "1 1000 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n5\n-5\n", 9,
                 "negative candela value");
  ExpectIesError(h + "1 1000 1 2 1 1 2 0 0 0\n1 1 10\n90 0\n0\n5 5\n", 6,
                 "vertical angles must ascend");
  ExpectIesError(h + "1 1000 1 2 2 1 2 0 0 0\n1 1 10\n0 90\n90 270\n5 5 5 5\n", 7,
                 "must start at 0");
  ExpectIesError(h + "1 1000 1 2 2 1 2 0 0 0\n1 1 10\n0 90\n0 45\n5 5 5 5\n", 7,
                 "not a type C symmetry");
  ExpectIesError(h + "1 1000 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n5 5 7\n", 8,
                 "more numbers than the angle counts");
  ExpectIesError(h + "1 1000 1 1 1 1 2 0 0 0\n1 1 10\n0\n0\n5\n", 4, "vertical angle count");
  ExpectIesError(h + "1 1000 0 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n5 5\n", 5, "multiplier");
  ExpectIesError(h + "1 1000 1 2 1 1 2 0 0 0\n1 1 10\n0 90\n0\n0 0\n", 7, "every value is 0");
  IesPhotometry p;
  Status s = ReadIesFile("/nonexistent/x.ies", &p);
  EXPECT_EQ(s.code(), StatusCode::kIOError);
  EXPECT_NE(s.message().find("/nonexistent/x.ies"), std::string::npos);
}

Status Schedule(const std::string& json, LuminaireSchedule* out, const std::string& dir = "") {
  return ParseLuminaireSchedule(json, "s.json", dir, out);
}

TEST(Luminaires, ScheduleGivesPhotometricLightsInRgbWatts) {
  TempDir tmp;
  std::ofstream(tmp.Sub("d.ies")) << std::string(kHeader)
                                  << "1 1000 1 3 1 1 2 0.5 0.5 0\n1 1 20\n0 45 90\n0\n100 80 10\n";
  LuminaireSchedule s;
  ASSERT_OK(Schedule(R"({"luminaires": [
      {"name": "panel", "position": [1, 2, 2.9], "lumens": 3600, "cct": 4000},
      {"name": "down", "position": [3, 2, 2.9], "ies": "d.ies", "cct": 3000, "aim": [0, 0, -2]},
      {"name": "scaled", "position": [3, 3, 2.9], "ies": "d.ies", "lumens": 500,
       "aim": [1, 0, 0]}]})",
                     &s, tmp.path()));
  ASSERT_EQ(s.luminaires.size(), 3u);
  // Lumens alone: a cosine emitter (its table, I = cos theta exactly, integrates to pi).
  const Light a = LuminaireLight(s.luminaires[0], {0, 0, 0}, 7);
  EXPECT_EQ(a.id, 7u);
  EXPECT_EQ(a.kind, LightKind::kGoniometric);
  EXPECT_NEAR(LuminousFlux(a.power), 3600, 3600 * 1e-6);
  EXPECT_NEAR(a.intensity->total(), kPi, 1e-12);
  EXPECT_NEAR(a.intensity->IntensityAt(60, 10), 0.5, 1e-6);
  const Vec3f c = BlackBodyRgb(4000);
  EXPECT_NEAR(a.power.x / a.power.z, c.x / c.z, 1e-5);
  // The file's own flux, its aim made unit and its C0 axis (+x) perpendicular.
  const Light b = LuminaireLight(s.luminaires[1], {1, 1, 0}, 8);
  EXPECT_NEAR(LuminousFlux(b.power), s.luminaires[1].table->total(), 1e-3);
  EXPECT_TRUE(b.edge_v == Vec3f(0, 0, -1));
  EXPECT_TRUE(b.edge_u == Vec3f(1, 0, 0));
  EXPECT_TRUE(b.position == Vec3f(2, 1, 2.9f));
  // Lumens with a file rescale it; an aim along x takes C0 along y.
  const Light d = LuminaireLight(s.luminaires[2], {0, 0, 0}, 9);
  EXPECT_NEAR(LuminousFlux(d.power), 500, 500 * 1e-6);
  EXPECT_TRUE(d.edge_u == Vec3f(0, 1, 0));
  Room room;
  room.lights = {a, b, d};
  EXPECT_OK(room.Validate());
}

TEST(Luminaires, BadSchedulesNameTheLuminaire) {
  auto expect = [](const std::string& json, const std::string& what) {
    LuminaireSchedule s;
    Status st = Schedule(json, &s);
    ASSERT_FALSE(st.ok()) << json;
    EXPECT_EQ(st.message().find('\n'), std::string::npos);
    EXPECT_EQ(st.message().rfind("s.json: ", 0), 0u) << st.message();
    EXPECT_NE(st.message().find(what), std::string::npos) << st.message();
  };
  expect("{", "not a JSON luminaire schedule");
  expect(R"({"lights": []})", "needs a \"luminaires\" array");
  expect(R"({"luminaires": []})", "lists no luminaire");
  expect(R"({"luminaires": [{"name": "a", "lumens": 10}]})", "luminaire 'a': needs \"position\"");
  expect(R"({"luminaires": [{"position": [0, 0, 0]}]})", "luminaire '#0': needs \"lumens\" or \"ies\"");
  expect(R"({"luminaires": [{"name": "a", "position": [0, 0, 0], "lumen": 5}]})",
         "unknown key \"lumen\"");
  expect(R"({"luminaires": [{"name": "a", "position": [0, 0, 0], "lumens": -5}]})",
         "\"lumens\" must be > 0");
  expect(R"({"luminaires": [{"name": "a", "position": [0, 0, 0], "lumens": 5, "cct": 900}]})",
         "outside 1667 to 25000 K");
  expect(R"({"luminaires": [{"name": "a", "position": [0, 0, 0], "lumens": 5, "aim": [0, 0, 0]}]})",
         "\"aim\" is zero");
  expect(R"({"luminaires": [{"name": "a", "position": [0, 0, 0], "lumens": 5, "c0": [0, 0, 3]}]})",
         "parallel to the aim");
  expect(R"({"luminaires": [{"name": "a", "position": [0, 0, 0], "ies": "/nonexistent.ies"}]})",
         "luminaire 'a': /nonexistent.ies: cannot read");
}

// Two rooms: luminaires land in the room containing them, the lights are renumbered building-wide
// in room order, the meta counts them; a luminaire in no room changes nothing.
TEST(Luminaires, PlacedInTheRoomContainingThemAndNumberedInRoomOrder) {
  TempDir tmp;
  const std::string dir = tmp.Sub("db");
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir, "two-rooms");
  ASSERT_TRUE(db);
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  Room r0, r1;
  ASSERT_OK(ReadRoom(txn, db->tables(), 0, &r0));
  ASSERT_OK(ReadRoom(txn, db->tables(), 1, &r1));
  txn.Close();
  ASSERT_EQ(r0.lights.size(), 1u);
  ASSERT_EQ(r1.lights.size(), 0u);
  // Room-local centres just under the ceiling.
  auto centre = [](const Room& r) {
    Bounds3f b;
    for (Vec3f v : r.vertices) b.Extend(v);
    return r.origin + Vec3d{(b.lo.x + b.hi.x) / 2.0, (b.lo.y + b.hi.y) / 2.0, b.hi.z - 0.05};
  };
  const Vec3d c0 = centre(r0), c1 = centre(r1);
  EXPECT_TRUE(RoomContainsPoint(r0, c0));
  EXPECT_FALSE(RoomContainsPoint(r0, c1));
  EXPECT_TRUE(RoomContainsPoint(r1, c1));
  EXPECT_FALSE(RoomContainsPoint(r0, c0 + Vec3d{0, 0, 1}));  // above the ceiling
  auto at = [](const char* name, Vec3d p) {
    char buf[256];
    std::snprintf(buf, sizeof buf, R"({"name": "%s", "position": [%.4f, %.4f, %.4f], "lumens": 1000})",
                  name, p.x, p.y, p.z);
    return std::string(buf);
  };
  LuminaireSchedule bad;
  ASSERT_OK(Schedule("{\"luminaires\": [" + at("in 1", c1) + ", " +
                         at("outside", c1 + Vec3d{0, 0, 5}) + "]}",
                     &bad));
  LuminairePlacement placed;
  Status s = PlaceLuminaires(db.get(), bad, false, &placed);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("s.json: luminaire 'outside' at ("), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("lies in no room"), std::string::npos);
  Room same;
  ASSERT_OK(db->env().BeginRead(&txn));
  ASSERT_OK(ReadRoom(txn, db->tables(), 1, &same));
  EXPECT_TRUE(same.lights.empty()) << "nothing written";
  txn.Close();

  LuminaireSchedule good;
  ASSERT_OK(Schedule("{\"luminaires\": [" + at("b", c1) + ", " + at("a", c0) + ", " +
                         at("c", c1 + Vec3d{0.5, 0, 0}) + "]}",
                     &good));
  ASSERT_OK(PlaceLuminaires(db.get(), good, /*keep_existing=*/true, &placed));
  EXPECT_EQ(placed.luminaires, 3u);
  EXPECT_EQ(placed.lights, 4u);
  EXPECT_EQ(placed.rooms_rewritten, 2u);
  EXPECT_NEAR(placed.lumens, 3000, 1e-9);
  ASSERT_OK(db->env().BeginRead(&txn));
  ASSERT_OK(ReadRoom(txn, db->tables(), 0, &r0));
  ASSERT_OK(ReadRoom(txn, db->tables(), 1, &r1));
  BuildingMeta meta;
  ASSERT_OK(ReadBuildingMeta(txn, db->tables(), &meta));
  RoomFacts facts;
  ASSERT_OK(ReadRoomFacts(txn, db->tables(), 1, &facts));
  txn.Close();
  ASSERT_EQ(r0.lights.size(), 2u);  // the preset's, then "a"
  EXPECT_EQ(r0.lights[0].kind, LightKind::kPoint);
  EXPECT_EQ(r0.lights[0].id, 0u);
  EXPECT_EQ(r0.lights[1].id, 1u);
  EXPECT_EQ(r0.lights[1].kind, LightKind::kGoniometric);
  ASSERT_EQ(r1.lights.size(), 2u);  // "b" then "c", schedule order
  EXPECT_EQ(r1.lights[0].id, 2u);
  EXPECT_EQ(r1.lights[1].id, 3u);
  EXPECT_NEAR(double(r1.lights[1].position.x - r1.lights[0].position.x), 0.5, 1e-4);
  EXPECT_EQ(meta.light_count, 4u);
  EXPECT_NE(meta.generator_params.find("\"luminaires\""), std::string::npos);
  EXPECT_EQ(facts.lights, 2u);
  ASSERT_EQ(facts.light_powers.size(), 2u);
  EXPECT_NEAR(LuminousFlux(facts.light_powers[0]), 1000, 1e-3);

  // Replacing: a second building, the preset's light dropped.
  db.reset();
  std::unique_ptr<BuildingDb> db2 = GeneratedBuilding(tmp.Sub("db2"), "two-rooms");
  ASSERT_OK(PlaceLuminaires(db2.get(), good, /*keep_existing=*/false, &placed));
  EXPECT_EQ(placed.lights, 3u);
  ASSERT_OK(db2->env().BeginRead(&txn));
  ASSERT_OK(ReadRoom(txn, db2->tables(), 0, &r0));
  ASSERT_EQ(r0.lights.size(), 1u);
  EXPECT_EQ(r0.lights[0].kind, LightKind::kGoniometric);
  EXPECT_EQ(r0.lights[0].id, 0u);
  txn.Close();  // before db2 closes
}

}  // namespace
}  // namespace cellar
