// The `cellar` command end to end, run as a user would run it, including the bad inputs: every
// failure must be one line on stderr naming the problem, a non-zero exit, and a database left
// byte for byte as it was.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "schema/building_db.h"
#include "schema/keys.h"
#include "tests/support/cellar_command.h"
#include "tests/support/files.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;

class CliTest : public ::testing::Test {
 protected:
  CommandResult Run(const std::string& args) { return RunCellar(tmp_.path(), args); }
  std::string Path(const std::string& name) const { return tmp_.Sub(name); }

  TempDir tmp_;
};

TEST_F(CliTest, WholePipelineOnTwoRooms) {
  const std::string db = Path("b");
  CommandResult r = Run("generate --preset two-rooms " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  r = Run("info --json " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["rooms"], 2);
  EXPECT_EQ(info["lights"], 1);
  EXPECT_GT(info["triangles"].get<uint64_t>(), 0u);

  r = Run("stats " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("not been traced"), std::string::npos);

  r = Run("trace --photons-per-light 20000 " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("impacts"), std::string::npos);
  EXPECT_NE(r.out.find("RssAnon"), std::string::npos);

  r = Run("stats --json " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto st = nlohmann::json::parse(r.out);
  ASSERT_EQ(st["rooms"].size(), 2u);
  const auto& t = st["totals"];
  EXPECT_EQ(t["emitted_paths"], 20000);
  EXPECT_EQ(t["emitted_paths"].get<uint64_t>(), t["absorbed_paths"].get<uint64_t>() +
                                                    t["escaped_paths"].get<uint64_t>() +
                                                    t["capped_paths"].get<uint64_t>());
  uint64_t impacts = 0, in = 0, out = 0;
  for (const auto& room : st["rooms"]) {
    impacts += room["impacts"].get<uint64_t>();
    in += room["photons_in"].get<uint64_t>();
    out += room["photons_out"].get<uint64_t>();
    EXPECT_GE(room["loads"].get<uint64_t>(), 1u);
  }
  EXPECT_EQ(impacts, t["impacts"].get<uint64_t>());
  EXPECT_EQ(in, out);
  EXPECT_GT(in, 0u);

  r = Run("stats --room 1 " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("neighbour 0"), std::string::npos);

  r = Run("maps " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Run("render " + db + " --width 64 --height 48 --spp 1 --out " + Path("i.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string png = ReadFileBytes(Path("i.png"));
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");

  r = Run("export " + db + " --obj " + Path("b.obj"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(Path("b.obj")));
  EXPECT_TRUE(fs::exists(Path("b.mtl")));

  // A second trace finds the work done.
  r = Run("trace --photons-per-light 20000 " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("already complete"), std::string::npos);
}

TEST_F(CliTest, HelpExplainsEveryCommand) {
  CommandResult r = Run("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* cmd : {"generate", "info", "export", "trace", "maps", "render", "stats"}) {
    EXPECT_NE(r.out.find(cmd), std::string::npos) << cmd;
  }
  r = Run("trace --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--photons-per-light"), std::string::npos);
}

TEST_F(CliTest, MissingDirectory) {
  ExpectOneLineError(Run("info " + Path("nowhere")), "no such database directory");
  ExpectOneLineError(Run("trace " + Path("nowhere")), "no such database directory");
  EXPECT_FALSE(fs::exists(Path("nowhere")));
}

TEST_F(CliTest, DirectoryThatIsNotADatabase) {
  fs::create_directory(Path("plain"));
  ExpectOneLineError(Run("stats " + Path("plain")), "not a Cellar database");
  ExpectOneLineError(Run("trace " + Path("plain")), "not a Cellar database");
  EXPECT_TRUE(fs::is_empty(Path("plain")));
}

TEST_F(CliTest, UnknownPreset) {
  ExpectUsageError(Run("generate --preset castle " + Path("c")), "generate",
                   "--preset: 'castle' is not one of lshape, box, ");
  EXPECT_FALSE(fs::exists(Path("c") + "/data.mdb"));
}

TEST_F(CliTest, RoomThatDoesNotExist) {
  const std::string db = Path("b");
  ASSERT_EQ(Run("generate --preset box " + db).exit_code, 0);
  const std::string before = ReadFileBytes(db + "/data.mdb");
  ExpectOneLineError(Run("stats --room 7 " + db), "room 7 does not exist");
  ExpectOneLineError(Run("export " + db + " --room 7 --obj " + Path("x.obj")),
                     "room 7 does not exist");
  ExpectOneLineError(
      Run("render " + db + " --no-indirect --camera 7 1 1 1 2 2 2 --out " + Path("x.png")),
      "room 7 does not exist");
  EXPECT_EQ(ReadFileBytes(db + "/data.mdb"), before);
}

TEST_F(CliTest, ImpossibleParameters) {
  const std::string db = Path("b");
  ASSERT_EQ(Run("generate --preset box " + db).exit_code, 0);
  ExpectOneLineError(Run("trace --photons-per-light 0 " + db), "--photons-per-light");
  ExpectOneLineError(Run("render " + db + " --width 0 --out " + Path("x.png")), "--width");
  ExpectOneLineError(Run("trace --no-such-option " + db), "--no-such-option");
  ExpectOneLineError(Run("probe " + db + " --room 0 --point 1 2"), "--point");
  ExpectOneLineError(Run("render " + db + " --out " + Path("x.png")), "has not been traced");
  ExpectUsageError(Run("trace --sync always " + db), "trace",
                   "--sync: 'always' is not one of full, ordered, periodic, none");
}

// Every --sync mode traces and builds the maps of the same building to the same digest.
TEST_F(CliTest, EverySyncModeGivesTheSameDatabase) {
  std::string first;
  for (const std::string mode : {"full", "ordered", "periodic", "none"}) {
    const std::string db = Path("b-" + mode);
    ASSERT_EQ(Run("generate --preset two-rooms " + db).exit_code, 0) << mode;
    ASSERT_EQ(Run("trace --sync " + mode + " --photons-per-light 2000 " + db).exit_code, 0) << mode;
    ASSERT_EQ(Run("maps --sync " + mode + " " + db).exit_code, 0) << mode;
    const CommandResult r = Run("digest " + db);
    ASSERT_EQ(r.exit_code, 0) << mode;
    if (first.empty()) first = r.out;
    EXPECT_EQ(r.out, first) << mode;
  }
}

// A database written by a newer Cellar is refused, and not touched.
TEST_F(CliTest, NewerFormatVersion) {
  const std::string db = Path("b");
  ASSERT_EQ(Run("generate --preset box " + db).exit_code, 0);
  {
    std::unique_ptr<BuildingDb> b;
    ASSERT_OK(BuildingDb::Open(db, BuildingOpenOptions(), &b));
    BuildingMeta m = b->meta();
    m.format_version = kBuildingFormatVersion + 1;
    ASSERT_TRUE(
        b->env()
            .Update([&](WriteTransaction& txn) { return WriteBuildingMeta(txn, b->tables(), m); })
            .ok());
  }
  const std::string before = ReadFileBytes(db + "/data.mdb");
  ExpectOneLineError(Run("info " + db), "newer than this build reads");
  ExpectOneLineError(Run("trace " + db), "newer than this build reads");
  EXPECT_EQ(ReadFileBytes(db + "/data.mdb"), before);
}

// A corrupted room record: the trace stops with the table and key named, and commits nothing.
TEST_F(CliTest, CorruptedRecord) {
  const std::string db = Path("b");
  ASSERT_EQ(Run("generate --preset two-rooms " + db).exit_code, 0);
  {
    std::unique_ptr<BuildingDb> b;
    ASSERT_OK(BuildingDb::Open(db, BuildingOpenOptions(), &b));
    ASSERT_TRUE(b->env()
                    .Update([&](WriteTransaction& txn) -> Status {
                      MappedBytes v;
                      CELLAR_RETURN_IF_ERROR(txn.Get(b->tables().rooms, RoomKey(1), &v));
                      std::string bytes = v.bytes().ToString();
                      bytes[bytes.size() / 2] ^= 0x20;
                      return txn.Put(b->tables().rooms, RoomKey(1), bytes);
                    })
                    .ok());
  }
  CommandResult r = Run("trace --photons-per-light 1000 " + db);
  ExpectOneLineError(r, "rooms key 00000001");
  EXPECT_NE(r.err.find("checksum"), std::string::npos);
  // Nothing of the failed trace was committed beyond its configuration: no impacts, no stats.
  std::unique_ptr<BuildingDb> b;
  ASSERT_OK(BuildingDb::Open(db, BuildingOpenOptions{.read_only = true}, &b));
  ReadTransaction rt;
  ASSERT_OK(b->env().BeginRead(&rt));
  uint64_t n = 1;
  ASSERT_OK(rt.Count(b->tables().impacts, &n));
  EXPECT_EQ(n, 0u);
}

// A truncated record (shorter than its header says) is named as such.
TEST_F(CliTest, TruncatedRecord) {
  const std::string db = Path("b");
  ASSERT_EQ(Run("generate --preset box " + db).exit_code, 0);
  {
    std::unique_ptr<BuildingDb> b;
    ASSERT_OK(BuildingDb::Open(db, BuildingOpenOptions(), &b));
    ASSERT_TRUE(b->env()
                    .Update([&](WriteTransaction& txn) -> Status {
                      MappedBytes v;
                      CELLAR_RETURN_IF_ERROR(txn.Get(b->tables().rooms, RoomKey(0), &v));
                      std::string bytes = v.bytes().ToString();
                      bytes.resize(bytes.size() - 10);
                      return txn.Put(b->tables().rooms, RoomKey(0), bytes);
                    })
                    .ok());
  }
  ExpectOneLineError(Run("trace " + db), "truncated");
}

}  // namespace
}  // namespace cellar
