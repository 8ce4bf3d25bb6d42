// TempDir: a fresh directory under /tmp for one test's databases and files, removed with
// everything in it when the object goes out of scope.
#pragma once

#include <string>

namespace cellar {

class TempDir {
 public:
  // Fails the current test (ADD_FAILURE) when the directory cannot be made; path() is then "".
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  // A path inside the directory (not created).
  std::string Sub(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace cellar
