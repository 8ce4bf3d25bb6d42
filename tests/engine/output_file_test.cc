// OutputFile: the destination changes only at a successful Commit, and then at once; every
// refusal names the path and the reason; no temporary file outlives the object.
#include "engine/output_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/files.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// The names in `dir`, sorted.
std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(OutputFile, CommitReplacesTheFileAndLeavesNothingElse) {
  TempDir dir;
  const std::string path = dir.Sub("image.png");
  WriteFile(path, "old");
  OutputFile out;
  ASSERT_OK(out.Open(path));
  EXPECT_EQ(Entries(dir.path()).size(), 2u) << "the temporary file sits beside the destination";
  std::fputs("new content", out.stream());
  EXPECT_EQ(ReadFileBytes(path), "old") << "nothing changes before Commit";
  ASSERT_OK(out.Commit());
  EXPECT_EQ(ReadFileBytes(path), "new content");
  EXPECT_EQ(Entries(dir.path()), std::vector<std::string>{"image.png"});
}

TEST(OutputFile, WithoutCommitTheOldFileStaysAndTheTemporaryFileGoes) {
  TempDir dir;
  const std::string path = dir.Sub("image.png");
  WriteFile(path, "old");
  {
    OutputFile out;
    ASSERT_OK(out.Open(path));
    std::fputs("half an image", out.stream());
    ASSERT_OK(out.Finish());
  }
  EXPECT_EQ(ReadFileBytes(path), "old");
  EXPECT_EQ(Entries(dir.path()), std::vector<std::string>{"image.png"});
  {
    OutputFile out;
    ASSERT_OK(out.Open(dir.Sub("new.png")));
  }
  EXPECT_EQ(Entries(dir.path()), std::vector<std::string>{"image.png"});
}

TEST(OutputFile, RefusesWhatCannotBeWrittenBeforeAnyWrite) {
  TempDir dir;
  struct Case {
    std::string path, reason;
  };
  std::filesystem::create_directory(dir.Sub("sub"));
  WriteFile(dir.Sub("file"), "x");
  // Root writes into any directory whatever its mode; sysfs refuses even root a new file (EACCES,
  // or EROFS where it is mounted read-only).
  std::string unwritable = "/sys/fs", refusal;
  if (::geteuid() != 0) {
    unwritable = dir.Sub("read-only");
    std::filesystem::create_directory(unwritable);
    ::chmod(unwritable.c_str(), 0555);
    refusal = "Permission denied";
  }
  const std::vector<Case> cases = {
      {dir.Sub("missing/x.png"),
       "cannot create a file in " + dir.Sub("missing") + ": No such file or directory"},
      {dir.Sub("sub"), "Is a directory"},
      {dir.Sub("sub/"), "names a directory"},
      {dir.Sub("file/x.png"), "Not a directory"},
      {"/dev/null", "not a regular file"},
      {unwritable + "/x.png", "cannot create a file in " + unwritable + ": " + refusal},
  };
  for (const Case& c : cases) {
    OutputFile out;
    const Status s = out.Open(c.path);
    EXPECT_EQ(s.code(), StatusCode::kIOError) << c.path;
    EXPECT_EQ(s.message().rfind(c.path + ": ", 0), 0u) << s.message();
    EXPECT_NE(s.message().find(c.reason), std::string::npos) << s.message();
    EXPECT_EQ(out.stream(), nullptr);
  }
  EXPECT_EQ(Entries(dir.path()).size(), ::geteuid() != 0 ? 3u : 2u);
}

TEST(OutputFile, KeepsTheModeOfTheFileItReplaces) {
  TempDir dir;
  const std::string path = dir.Sub("shared.obj");
  WriteFile(path, "old");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  OutputFile out;
  ASSERT_OK(out.Open(path));
  ASSERT_OK(out.Commit());
  struct stat st;
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);

  // A new file: 0666 less the umask, as for any file the process creates.
  const mode_t mask = ::umask(022);
  OutputFile fresh;
  ASSERT_OK(fresh.Open(dir.Sub("new.obj")));
  ASSERT_OK(fresh.Commit());
  ::umask(mask);
  ASSERT_EQ(::stat(dir.Sub("new.obj").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0644u);
}

// RLIMIT_FSIZE, with SIGXFSZ ignored as the `cellar` command ignores it, makes the write fail
// with EFBIG: the failure is reported by Finish, and Commit leaves the old file.
TEST(OutputFile, AWriteErrorIsReportedAndTheOldFileKept) {
  TempDir dir;
  const std::string path = dir.Sub("big.png");
  WriteFile(path, "old");
  OutputFile out;
  ASSERT_OK(out.Open(path));
  const std::string block(1 << 16, 'x');
  struct rlimit saved;
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  void (*saved_handler)(int) = ::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  for (int i = 0; i < 64; ++i) std::fwrite(block.data(), 1, block.size(), out.stream());
  const Status s = out.Commit();
  ::setrlimit(RLIMIT_FSIZE, &saved);
  ::signal(SIGXFSZ, saved_handler);
  EXPECT_EQ(s.code(), StatusCode::kIOError);
  EXPECT_EQ(s.message(), path + ": write failed: File too large");
  EXPECT_EQ(ReadFileBytes(path), "old");
  EXPECT_EQ(Entries(dir.path()), std::vector<std::string>{"big.png"});
}

}  // namespace
}  // namespace cellar
