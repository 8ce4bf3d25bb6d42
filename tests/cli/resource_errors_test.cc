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

#include "tests/cli/cli_test_util.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;

// An address-space limit (KiB) under which `cellar` starts and renders a small image (it maps
// about 0.5 GiB to do that: the heap's reservation, Embree's device, the database) but far below
// what a 16384x16384 image needs (about 10 GiB).
constexpr const char* kAddressSpaceLimit = "ulimit -v 3000000";

class ResourceErrorsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/cellar-resource-test-XXXXXX";
    dir_ = mkdtemp(tmpl);
  }
  void TearDown() override { fs::remove_all(dir_); }

  CommandResult Run(const std::string& args) { return RunCellar(dir_, args); }
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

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
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (name != "stdout" && name != "stderr") names.insert(name);
    }
    return names;
  }

  std::string dir_;
};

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
  const CommandResult r =
      RunCellarLimited(dir_, kAddressSpaceLimit, "trace --restart --portal-rows 4000000000 " + db);
  ExpectOneLineError(r, "cellar trace: out of memory (std::bad_alloc)");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(ReadFileBytes(db + "/data.mdb") == before) << "the database changed";
}

}  // namespace
}  // namespace cellar
