// Crash safety, end to end: real `cellar trace` and `cellar maps` processes killed with SIGKILL at
// many points, then resumed, must give exactly the results of an uninterrupted run (same digest,
// same ledger); a run that hits its size limit stops with one line, the database intact, and
// resumes once there is room.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Output {
  int exit_code = -1;
  bool killed = false;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

class ResumeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/cellar-resume-test-XXXXXX";
    dir_ = mkdtemp(tmpl);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `cellar args...`; when kill_after_ms >= 0, sends SIGKILL after that delay if it is still
  // running.
  Output Run(const std::vector<std::string>& args, int kill_after_ms = -1) {
    const std::string out = dir_ + "/stdout", err = dir_ + "/stderr";
    pid_t pid = fork();
    if (pid == 0) {
      int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(o, 1);
      dup2(e, 2);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(CELLAR_COMMAND));
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(CELLAR_COMMAND, argv.data());
      _exit(127);
    }
    Output r;
    int status = 0;
    if (kill_after_ms >= 0) {
      auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kill_after_ms);
      while (std::chrono::steady_clock::now() < deadline) {
        if (waitpid(pid, &status, WNOHANG) == pid) goto done;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      kill(pid, SIGKILL);
    }
    waitpid(pid, &status, 0);
  done:
    r.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = Slurp(out);
    r.err = Slurp(err);
    return r;
  }

  std::string Digest(const std::string& db) {
    Output r = Run({"digest", db});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out.substr(0, 32);
  }

  nlohmann::json Totals(const std::string& db) {
    Output r = Run({"stats", "--json", db});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out)["totals"];
  }

  // The ledger holds exactly, nothing is in flight, and every room's portal flows agree.
  void ExpectExactLedger(const std::string& db) {
    Output r = Run({"stats", "--json", db});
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

  std::string dir_;
};

TEST_F(ResumeTest, KilledTraceAndMapsResumeToTheSameResult) {
  const std::string clean = dir_ + "/clean", crashed = dir_ + "/crashed";
  ASSERT_EQ(Run({"generate", "--preset", "lshape", clean}).exit_code, 0);
  fs::copy(clean, crashed, fs::copy_options::recursive);
  const std::vector<std::string> trace = {"trace", "--photons-per-light", "20000"};

  auto with_db = [](std::vector<std::string> args, const std::string& db) {
    args.push_back(db);
    return args;
  };
  Output r = Run(with_db(trace, clean));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // Kill the trace at increasing delays until a run completes by itself.
  int kills = 0;
  for (int attempt = 0; attempt < 40; ++attempt) {
    r = Run(with_db(trace, crashed), 60 + 45 * attempt);
    if (!r.killed) break;
    ++kills;
  }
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
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GE(map_kills, 1);
  EXPECT_EQ(Digest(clean), Digest(crashed));
}

TEST_F(ResumeTest, SizeLimitStopsCleanlyAndTheRunResumes) {
  const std::string clean = dir_ + "/clean", small = dir_ + "/small";
  ASSERT_EQ(Run({"generate", "--preset", "lshape", clean}).exit_code, 0);
  fs::copy(clean, small, fs::copy_options::recursive);
  ASSERT_EQ(Run({"trace", "--photons-per-light", "20000", clean}).exit_code, 0);

  // 20,000 photons per light store about 1.7 million impacts (~40 MB): a 16 MiB limit stops
  // the run part-way.
  Output r = Run({"trace", "--photons-per-light", "20000", "--max-db-gb", "0.015625", small});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(small), std::string::npos) << r.err;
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
  const std::string db = dir_ + "/b";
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
