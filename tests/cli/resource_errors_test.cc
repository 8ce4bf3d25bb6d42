// Resources that run out are errors like any other: a render that cannot fit in the memory the
// process may have, an output file that cannot be written, a write that meets a file size limit,
// an allocation that fails. Each is one line on stderr and exit 1, is found before the work
// wherever it can be, and leaves the database and any existing output file as they were.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "engine/process_memory.h"
#include "tests/support/cellar_command.h"
#include "tests/support/files.h"
#include "tests/support/sanitizers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;

// An address-space limit (KiB) under which `cellar` starts and renders a small image (it maps
// about 0.5 GiB to do that: the heap's reservation, Embree's device, the database) but far below
// what a 16384x16384 image needs (about 10 GiB).
constexpr const char* kAddressSpaceLimit = "ulimit -v 3000000";

class ResourceErrorsTest : public ::testing::Test {
 protected:
  CommandResult Run(const std::string& args) { return RunCellar(tmp_.path(), args); }
  std::string Path(const std::string& name) const { return tmp_.Sub(name); }

  // Two rooms traced and mapped: a render crosses the portal, so it commits to the database.
  std::string TracedDatabase() {
    const std::string db = Path("b");
    EXPECT_EQ(Run("generate --preset two-rooms " + db).exit_code, 0);
    EXPECT_EQ(Run("trace --photons-per-light 2000 " + db).exit_code, 0);
    EXPECT_EQ(Run("maps " + db).exit_code, 0);
    return db;
  }

  // The names in the test's directory, but the captured stdout and stderr.
  std::set<std::string> Entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(tmp_.path())) {
      const std::string name = e.path().filename().string();
      if (name != "stdout" && name != "stderr") names.insert(name);
    }
    return names;
  }

  TempDir tmp_;
};

TEST_F(ResourceErrorsTest, RenderThatCannotFitInMemoryIsRefusedBeforeItStarts) {
  if (kUnderAddressSanitizer) {
    GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: no ulimit -v fits it";
  }
  const std::string db = TracedDatabase();
  const std::string before = ReadFileBytes(db + "/data.mdb");
  std::ofstream(Path("big.png")) << "an earlier image";
  const CommandResult r = RunCellarLimited(
      tmp_.path(), kAddressSpaceLimit,
      "render " + db + " --width 16384 --height 16384 --spp 1 --out " + Path("big.png"));
  ExpectOneLineError(r, "cellar render: a 16384x16384 image at 1 sample per pixel needs about ");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(" GiB of memory; "), std::string::npos) << r.err;
  // The ulimit binds, unless the machine itself has less to give.
  if (ReadMemoryHeadroom().bytes > (uint64_t(3) << 30)) {
    EXPECT_NE(r.err.find(" are available (ulimit -v)"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(ReadFileBytes(Path("big.png")) == "an earlier image") << "big.png was replaced";
  EXPECT_TRUE(ReadFileBytes(db + "/data.mdb") == before) << "the database changed";
  EXPECT_EQ(Entries(), (std::set<std::string>{"b", "big.png"}));

  // The estimate refuses what cannot fit, not what can: a small image renders under that limit.
  const CommandResult small = RunCellarLimited(
      tmp_.path(), kAddressSpaceLimit,
      "render " + db + " --width 64 --height 48 --spp 1 --out " + Path("small.png"));
  EXPECT_EQ(small.exit_code, 0) << small.err;
}

TEST_F(ResourceErrorsTest, RenderToAnUnwritableOutputIsRefusedBeforeItStarts) {
  const std::string db = TracedDatabase();
  const std::string before = ReadFileBytes(db + "/data.mdb");
  fs::create_directory(Path("image.png"));
  // Root writes into a directory whatever its mode; sysfs refuses even root a new file (EACCES,
  // or EROFS where it is mounted read-only).
  std::string unwritable = "/sys/fs", refusal;
  if (::geteuid() != 0) {
    unwritable = Path("read-only");
    fs::create_directory(unwritable);
    ::chmod(unwritable.c_str(), 0555);
    refusal = "Permission denied";
  }
  struct Case {
    std::string out, reason;
  };
  const Case cases[] = {
      {Path("missing/x.png"),
       "cannot create a file in " + Path("missing") + ": No such file or directory"},
      {Path("image.png"), "Is a directory"},
      {unwritable + "/x.png", "cannot create a file in " + unwritable + ": " + refusal},
  };
  for (const Case& c : cases) {
    // Were the render run first, its batches would commit to the database: it stays as it was.
    const CommandResult r = Run("render " + db + " --out " + c.out);
    ExpectOneLineError(r, "cellar render: --out " + c.out + ": " + c.reason, c.out);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(ReadFileBytes(db + "/data.mdb") == before) << "the database changed: " << c.out;
  }
  EXPECT_FALSE(fs::exists(Path("missing")));
  EXPECT_TRUE(fs::is_empty(Path("image.png")));
  EXPECT_EQ(Entries().count("x.png"), 0u);
}

TEST_F(ResourceErrorsTest, RenderWritesOnlyPngAndExrFiles) {
  const std::string db = TracedDatabase();
  const std::string before = ReadFileBytes(db + "/data.mdb");
  const CommandResult r = Run("render " + db + " --width 32 --height 24 --out " + Path("x.tif"));
  ExpectOneLineError(r, "cellar render: --out " + Path("x.tif") + ": unknown image type");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(Path("x.tif")));
  EXPECT_TRUE(ReadFileBytes(db + "/data.mdb") == before) << "the database changed";
  // The extension in any case.
  const CommandResult upper =
      Run("render " + db + " --width 32 --height 24 --out " + Path("x.PNG"));
  ASSERT_EQ(upper.exit_code, 0) << upper.err;
  EXPECT_EQ(ReadFileBytes(Path("x.PNG")).substr(1, 3), "PNG");
  const CommandResult exr = Run("render " + db + " --width 32 --height 24 --out " + Path("x.EXR"));
  ASSERT_EQ(exr.exit_code, 0) << exr.err;
  EXPECT_EQ(ReadFileBytes(Path("x.EXR")).substr(0, 4), std::string("\x76\x2f\x31\x01", 4));
}

TEST_F(ResourceErrorsTest, ExportChecksBothFilesBeforeWritingEither) {
  const std::string db = Path("box");
  ASSERT_EQ(Run("generate --preset box " + db).exit_code, 0);
  ExpectOneLineError(Run("export " + db + " --obj " + Path("missing/b.obj")),
                     Path("missing/b.obj") + ": cannot create a file in " + Path("missing") +
                         ": No such file or directory");
  EXPECT_FALSE(fs::exists(Path("missing")));

  // The MTL beside the OBJ cannot be written (a directory holds its name): the OBJ written
  // earlier keeps its content.
  std::ofstream(Path("b.obj")) << "an earlier export";
  fs::create_directory(Path("b.mtl"));
  const CommandResult r = Run("export " + db + " --obj " + Path("b.obj"));
  ExpectOneLineError(r, Path("b.mtl") + ": Is a directory");
  EXPECT_TRUE(ReadFileBytes(Path("b.obj")) == "an earlier export") << "b.obj was replaced";
  EXPECT_EQ(Entries(), (std::set<std::string>{"box", "b.obj", "b.mtl"}));
}

// A write that meets the file size limit (ulimit -f) fails the render with one line, after the
// render, and the image the render would have replaced is still the old one.
TEST_F(ResourceErrorsTest, AFailedWriteLeavesTheEarlierImage) {
  // The box untraced, direct light only (--preview): no photons, so the database stays small.
  const std::string db = Path("box");
  ASSERT_EQ(Run("generate --preset box " + db).exit_code, 0);
  const std::string out = Path("image.png");
  const std::string render =
      "render " + db + " --preview --no-indirect --width 1024 --height 1024 --spp 1 --out " + out;
  // 96 KiB (the shell counts 512-byte blocks): more than the database file, whose writes must go
  // through, less than the image (about 130 KiB).
  constexpr uint64_t kLimitBytes = 96 << 10;
  ASSERT_LT(fs::file_size(db + "/data.mdb"), kLimitBytes);
  std::ofstream(out) << "an earlier image";
  const CommandResult r =
      RunCellarLimited(tmp_.path(), "ulimit -f " + std::to_string(kLimitBytes / 512), render);
  ExpectOneLineError(r, out + ": write failed: File too large");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(ReadFileBytes(out) == "an earlier image") << out << " was replaced";
  EXPECT_EQ(Entries(), (std::set<std::string>{"box", "image.png"}));

  const CommandResult ok = Run(render);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_GT(fs::file_size(out), kLimitBytes);
  EXPECT_EQ(ReadFileBytes(out).substr(1, 3), "PNG");
  EXPECT_EQ(Entries(), (std::set<std::string>{"box", "image.png"}));
}

// Whatever a command fails to allocate, it says so in one line naming the command and exits 1,
// never an abort. The trace reserves its portal table (--portal-rows rows of 40 bytes) when it
// starts: 4e9 rows are 160 GB, which the address-space limit refuses even where the kernel
// would overcommit them.
TEST_F(ResourceErrorsTest, AFailedAllocationIsOneLineNamingTheCommand) {
  if (kUnderAddressSanitizer) {
    GTEST_SKIP() << "AddressSanitizer reports a failed allocation itself and stops the process";
  }
  const std::string db = TracedDatabase();
  const std::string before = ReadFileBytes(db + "/data.mdb");
  const CommandResult r = RunCellarLimited(tmp_.path(), kAddressSpaceLimit,
                                           "trace --restart --portal-rows 4000000000 " + db);
  ExpectOneLineError(r, "cellar trace: out of memory (std::bad_alloc)");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(ReadFileBytes(db + "/data.mdb") == before) << "the database changed";
}

}  // namespace
}  // namespace cellar
