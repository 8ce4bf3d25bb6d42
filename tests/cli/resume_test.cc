// Crash safety, end to end: real `cellar trace` and `cellar maps` processes killed with SIGKILL at
// many points, then resumed, must give exactly the results of an uninterrupted run (same digest,
// same ledger); a run that hits its size limit stops with one line, the database intact, and
// resumes once there is room.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/cellar_command.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;

class ResumeTest : public ::testing::Test {
 protected:
  // Runs `cellar args...`; when kill_after_ms >= 0, sends SIGKILL after that delay if it is still
  // running.
  CommandResult Run(const std::vector<std::string>& args, int kill_after_ms = -1) {
    return RunCellarArgv(tmp_.path(), args, kill_after_ms);
  }

  std::string Digest(const std::string& db) {
    CommandResult r = Run({"digest", db});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out.substr(0, 32);
  }

  nlohmann::json Totals(const std::string& db) {
    CommandResult r = Run({"stats", "--json", db});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out)["totals"];
  }

  // The ledger holds exactly, nothing is in flight, and every room's portal flows agree.
  void ExpectExactLedger(const std::string& db) {
    CommandResult r = Run({"stats", "--json", db});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    const auto& t = j["totals"];
    EXPECT_EQ(t["paths_in_flight"], 0);
    EXPECT_EQ(t["emitted_paths"].get<uint64_t>(), t["absorbed_paths"].get<uint64_t>() +
                                                      t["escaped_paths"].get<uint64_t>() +
                                                      t["capped_paths"].get<uint64_t>());
    std::map<std::pair<uint64_t, uint64_t>, uint64_t> out, in;
    for (const auto& room : j["rooms"]) {
      for (const auto& n : room["neighbours"]) {
        out[{room["id"], n["room"]}] = n["photons_out"];
        in[{n["room"], room["id"]}] = n["photons_in"];
      }
    }
    for (const auto& [edge, count] : out) EXPECT_EQ(count, in[edge]);
  }

  TempDir tmp_;
};

TEST_F(ResumeTest, KilledTraceAndMapsResumeToTheSameResult) {
  const std::string clean = tmp_.Sub("clean"), crashed = tmp_.Sub("crashed");
  ASSERT_EQ(Run({"generate", "--preset", "lshape", clean}).exit_code, 0);
  fs::copy(clean, crashed, fs::copy_options::recursive);
  const std::vector<std::string> trace = {"trace", "--photons-per-light", "20000"};

  auto with_db = [](std::vector<std::string> args, const std::string& db) {
    args.push_back(db);
    return args;
  };
  CommandResult r = Run(with_db(trace, clean));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // Kill the trace at increasing delays until a run completes by itself; on a machine slow
  // enough that none did (a sanitized build beside other jobs), the last run goes to its end.
  int kills = 0;
  for (int attempt = 0; attempt < 40; ++attempt) {
    r = Run(with_db(trace, crashed), 60 + 45 * attempt);
    if (!r.killed) break;
    ++kills;
  }
  if (r.killed) r = Run(with_db(trace, crashed));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GE(kills, 3) << "the trace finished before it could be interrupted";
  ExpectExactLedger(crashed);
  auto a = Totals(clean), b = Totals(crashed);
  for (const char* k : {"emitted_paths", "absorbed_paths", "escaped_paths", "capped_paths",
                        "impacts", "photons_in", "photons_out"}) {
    EXPECT_EQ(a[k], b[k]) << k;
  }
  EXPECT_EQ(Digest(clean), Digest(crashed));

  // The same for the photon maps.
  ASSERT_EQ(Run({"maps", clean}).exit_code, 0);
  int map_kills = 0;
  for (int attempt = 0; attempt < 40; ++attempt) {
    r = Run({"maps", crashed}, 30 + 30 * attempt);
    if (!r.killed) break;
    ++map_kills;
  }
  if (r.killed) r = Run({"maps", crashed});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GE(map_kills, 1);
  EXPECT_EQ(Digest(clean), Digest(crashed));
}

TEST_F(ResumeTest, SizeLimitStopsCleanlyAndTheRunResumes) {
  const std::string clean = tmp_.Sub("clean"), small = tmp_.Sub("small");
  ASSERT_EQ(Run({"generate", "--preset", "lshape", clean}).exit_code, 0);
  fs::copy(clean, small, fs::copy_options::recursive);
  ASSERT_EQ(Run({"trace", "--photons-per-light", "20000", clean}).exit_code, 0);

  // 20,000 photons per light store about 1.7 million impacts (~40 MB): a 16 MiB limit stops
  // the run part-way.
  CommandResult r =
      Run({"trace", "--photons-per-light", "20000", "--max-db-gb", "0.015625", small});
  ExpectOneLineError(r, small);
  EXPECT_NE(r.err.find("size limit of 16 MiB"), std::string::npos) << r.err;
  auto partial = Totals(small);
  EXPECT_GT(partial["emitted_paths"].get<uint64_t>(), 0u);
  EXPECT_LT(partial["emitted_paths"].get<uint64_t>(),
            Totals(clean)["emitted_paths"].get<uint64_t>());
  // The committed part is consistent: the ledger balances with the photons still in flight.
  EXPECT_EQ(partial["emitted_paths"].get<uint64_t>(),
            partial["absorbed_paths"].get<uint64_t>() + partial["escaped_paths"].get<uint64_t>() +
                partial["capped_paths"].get<uint64_t>() +
                partial["paths_in_flight"].get<uint64_t>());

  r = Run({"trace", "--photons-per-light", "20000", small});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectExactLedger(small);
  EXPECT_EQ(Digest(clean), Digest(small));
}

TEST_F(ResumeTest, RestartGivesTheSameResultAgain) {
  const std::string db = tmp_.Sub("b");
  ASSERT_EQ(Run({"generate", "--preset", "two-rooms", db}).exit_code, 0);
  ASSERT_EQ(Run({"trace", "--photons-per-light", "20000", "--threads", "1", db}).exit_code, 0);
  const std::string first = Digest(db);
  ASSERT_EQ(
      Run({"trace", "--restart", "--photons-per-light", "20000", "--threads", "2", db}).exit_code,
      0);
  EXPECT_EQ(Digest(db), first);
  ASSERT_EQ(
      Run({"trace", "--restart", "--photons-per-light", "20000", "--seed", "2", db}).exit_code, 0);
  EXPECT_NE(Digest(db), first);
}

}  // namespace
}  // namespace cellar
