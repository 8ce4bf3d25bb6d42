// Status: the result of every call that crosses the engine/ or schema/ boundary.
//
// A Status is either OK or carries a code and a one-line message that names what failed (the LMDB
// call, the table, the key). "Not found" is an ordinary result, tested with IsNotFound(), not an
// error to report. Nothing below this boundary throws.
//
// Thread safety: a Status is a value; distinct objects may be used from distinct threads.
#pragma once

#include <string>
#include <string_view>
#include <utility>

namespace cellar {

enum class StatusCode : unsigned char {
  kOk = 0,
  kNotFound,
  kCorruption,       // a record failed its framing, checksum or codec checks
  kInvalidArgument,  // the caller asked for something impossible
  kIOError,          // the operating system refused (permissions, missing directory, ...)
  kNoSpace,          // the disk or the configured size limit is full
  kBusy,             // another process holds what we need (for example the tracer lock)
  kVersionMismatch,  // written by a newer format than this build reads
  kNotReady,         // an earlier stage is unfinished, or a derived record does not match it
};

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  static Status OK() { return Status(); }
  static Status NotFound(std::string msg) { return Status(StatusCode::kNotFound, std::move(msg)); }
  static Status Corruption(std::string msg) {
    return Status(StatusCode::kCorruption, std::move(msg));
  }
  static Status InvalidArgument(std::string msg) {
    return Status(StatusCode::kInvalidArgument, std::move(msg));
  }
  static Status IOError(std::string msg) { return Status(StatusCode::kIOError, std::move(msg)); }
  static Status NoSpace(std::string msg) { return Status(StatusCode::kNoSpace, std::move(msg)); }
  static Status Busy(std::string msg) { return Status(StatusCode::kBusy, std::move(msg)); }
  static Status VersionMismatch(std::string msg) {
    return Status(StatusCode::kVersionMismatch, std::move(msg));
  }
  static Status NotReady(std::string msg) { return Status(StatusCode::kNotReady, std::move(msg)); }

  bool ok() const { return code_ == StatusCode::kOk; }
  bool IsNotFound() const { return code_ == StatusCode::kNotFound; }
  bool IsCorruption() const { return code_ == StatusCode::kCorruption; }
  bool IsNoSpace() const { return code_ == StatusCode::kNoSpace; }
  bool IsNotReady() const { return code_ == StatusCode::kNotReady; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // "corruption: impacts key 00000003.00000000.00000001: checksum mismatch".
  std::string ToString() const;

  // Returns a copy whose message is prefixed by `context` and ": ".
  Status WithContext(std::string_view context) const;

 private:
  Status(StatusCode code, std::string msg) : code_(code), message_(std::move(msg)) {}
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

const char* StatusCodeName(StatusCode code);

}  // namespace cellar

// Returns early from the enclosing function when `expr` is not OK. The status variable's name is
// unique per use, so the macro nests (a lambda body inside a call wrapped in the macro).
#define CELLAR_STATUS_CONCAT_INNER(a, b) a##b
#define CELLAR_STATUS_CONCAT(a, b) CELLAR_STATUS_CONCAT_INNER(a, b)
#define CELLAR_RETURN_IF_ERROR(expr) \
  CELLAR_RETURN_IF_ERROR_IMPL(CELLAR_STATUS_CONCAT(_cellar_status_, __COUNTER__), expr)
#define CELLAR_RETURN_IF_ERROR_IMPL(var, expr) \
  do {                                         \
    ::cellar::Status var = (expr);             \
    if (!var.ok()) return var;                 \
  } while (0)
