// OutputFile: a file that a command writes whole or not at all.
//
// Open(path) checks, before any work is done, that `path` can be written, and creates the file's
// temporary sibling ".NAME.cellar-XXXXXX" in the same directory (O_CREAT | O_EXCL); the caller
// writes through stream(); Commit() puts the data on disk (fsync) and renames the temporary file
// over `path`. The rename is atomic and the directory is the same, so a reader, or the file after
// a crash, has the old content or the new, never a part. An OutputFile destroyed without a
// successful Commit removes its temporary file and leaves `path` as it was: an image that takes
// hours to render is refused before it starts when it could not be saved, and a failed command
// does not destroy the file it would have replaced. (A process killed between Open and Commit
// leaves its hidden temporary file behind.)
//
// The new file gets the permission bits a file created in place would have: those of the file it
// replaces, or 0666 less the umask (and the directory's default ACL) for a new one. A symbolic
// link at `path` is replaced by the file, not written through.
//
// It lives in engine/, the lowest layer, which already does the process's file I/O and reports
// it as Status: the writers above it (the renderer's PNG, the modeler's OBJ export) use it
// themselves, so that their own contract is "all or nothing", and cli/ opens it before the work.
//
// Thread safety: one thread at a time.
#pragma once

#include <sys/types.h>

#include <cstdio>
#include <string>

#include "engine/status.h"

namespace cellar {

class OutputFile {
 public:
  OutputFile() = default;
  ~OutputFile();  // removes the temporary file unless Commit succeeded
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Creates the temporary file beside `path`. IOError "PATH: REASON" (REASON ending with
  // strerror where the system refused) when `path` is a directory or another file that is not a
  // regular one, exists and may not be written, or names a directory that does not exist or
  // refuses a new file. REQUIRES: not open yet.
  Status Open(const std::string& path);

  // The buffered stream onto the temporary file, from a successful Open until Finish.
  FILE* stream() const { return file_; }
  const std::string& path() const { return path_; }

  // Flushes the stream, writes the data to disk and closes it: every write error shows up here,
  // as IOError "PATH: write failed: REASON". A caller that renames several files together
  // finishes them all first. Idempotent: a second call returns the first one's result.
  Status Finish();

  // Finish, then renames the temporary file over `path`. On failure the temporary file is
  // removed and `path` is untouched.
  Status Commit();

 private:
  // The stream's writes (fopencookie): they keep the first write's errno, which a FILE* forgets.
  static ssize_t WriteToFile(void* self, const char* data, size_t size);

  std::string path_, temp_path_;
  int fd_ = -1;
  int write_errno_ = 0;  // the first failed write's errno
  FILE* file_ = nullptr;
  Status finished_;
  bool finish_called_ = false;
  bool committed_ = false;
};

}  // namespace cellar
