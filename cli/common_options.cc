#include "cli/common_options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace cellar {
namespace {

// The shortest text that reads back as v: "0.5", "16384", "1e+06".
std::string NumberText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

}  // namespace

CLI::Validator IntegerBetween(int64_t lo, int64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        errno = 0;
        const long long v = std::strtoll(begin, &end, 10);
        // strtoll skips leading spaces; an integer option takes none.
        const bool integer = !text.empty() && !std::isspace(static_cast<unsigned char>(text[0])) &&
                             end == begin + text.size();
        if (!integer) return text + " is not an integer";
        if (errno == ERANGE || v < lo || v > hi) {
          return text + " is not between " + std::to_string(lo) + " and " + std::to_string(hi);
        }
        return {};
      },
      "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

CLI::Validator NumberAbove(double lo, bool inclusive, double hi) {
  const bool bounded = hi < std::numeric_limits<double>::max();
  std::string range = (inclusive ? ">= " : "> ") + NumberText(lo);
  if (bounded) range = (inclusive ? "[" : "(") + NumberText(lo) + ", " + NumberText(hi) + "]";
  return CLI::Validator(
      [lo, inclusive, hi, bounded](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(begin, &end);
        const bool number = !text.empty() && !std::isspace(static_cast<unsigned char>(text[0])) &&
                            end == begin + text.size() && std::isfinite(v) && errno != ERANGE;
        if (!number) return text + " is not a number";
        if ((inclusive ? v >= lo : v > lo) && v <= hi) return {};
        if (bounded) {
          return text + " is not between " + NumberText(lo) + " and " + NumberText(hi);
        }
        return text + (inclusive ? " is below " : " is not above ") + NumberText(lo);
      },
      range);
}

CLI::Validator NumberBetween(double lo, double hi) { return NumberAbove(lo, true, hi); }

CLI::Validator FiniteNumber() {
  return NumberAbove(std::numeric_limits<double>::lowest(), true).description("");
}

CLI::Validator UnsignedInteger() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        errno = 0;
        std::strtoull(begin, &end, 10);
        // strtoull takes leading spaces and a minus sign (it negates); a seed takes neither.
        const bool integer = !text.empty() && std::isdigit(static_cast<unsigned char>(text[0])) &&
                             end == begin + text.size();
        if (!integer) return text + " is not an integer";
        if (errno == ERANGE) return text + " is not between 0 and 18446744073709551615";
        return {};
      },
      "");
}

const Choices<AccelKind>& AccelChoices() {
  static const Choices<AccelKind> choices = {
      {AccelKindName(AccelKind::kEmbree), AccelKind::kEmbree},
      {AccelKindName(AccelKind::kGrid), AccelKind::kGrid}};
  return choices;
}

const Choices<SyncMode>& SyncChoices() {
  static const Choices<SyncMode> choices = {{"full", SyncMode::kFull},
                                            {"ordered", SyncMode::kOrdered},
                                            {"periodic", SyncMode::kPeriodic},
                                            {"none", SyncMode::kNone}};
  return choices;
}

const Choices<IrradianceFilter>& FilterChoices() {
  static const Choices<IrradianceFilter> choices = {
      {IrradianceFilterName(IrradianceFilter::kConstant), IrradianceFilter::kConstant},
      {IrradianceFilterName(IrradianceFilter::kCone), IrradianceFilter::kCone},
      {IrradianceFilterName(IrradianceFilter::kEpanechnikov), IrradianceFilter::kEpanechnikov}};
  return choices;
}

CLI::Option* AddThreadsOption(CLI::App& cmd, int* threads, const std::string& what) {
  return cmd.add_option("--threads", *threads, what + " (0: every core)")
      ->capture_default_str()
      ->check(IntegerBetween(0, kMaxThreads));
}

void StorageOptions::ApplyTo(BuildingOpenOptions* o) const {
  o->write_map = write_map;
  o->no_readahead = no_readahead;
  o->sync = sync;
  if (max_db_gb > 0) {
    o->max_map_bytes = uint64_t(max_db_gb * double(uint64_t(1) << 30));
    o->initial_map_bytes = std::min(o->initial_map_bytes, o->max_map_bytes);
  }
}

Status OpenForJob(const std::string& path, const StorageOptions& storage, const std::string& job,
                  std::unique_ptr<BuildingDb>* db) {
  BuildingOpenOptions open;
  storage.ApplyTo(&open);
  CELLAR_RETURN_IF_ERROR(BuildingDb::Open(path, open, db));
  return (*db)->env().LockForJob(job);
}

void AddStorageOptions(CLI::App& cmd, StorageOptions* options) {
  AddChoiceOption(cmd, "--sync", &options->sync, SyncChoices(),
                  "What a power loss can undo (a killed process loses nothing in any mode). "
                  "full: nothing, every commit is on disk when it returns; ordered: the last "
                  "commit at most (its pages are on disk when it returns, the page that makes it "
                  "current goes with the next commit); periodic: the last 5 s; none: the OS "
                  "decides (with periodic and none, a filesystem that reorders writes can also be "
                  "left with a damaged database)",
                  "ordered");
  cmd.add_option("--max-db-gb", options->max_db_gb,
                 "Stop with an error, the database intact, before it grows past this size (GiB; "
                 "0: no limit but the disk)")
      ->capture_default_str()
      ->check(NumberAbove(0, /*inclusive=*/true));
  cmd.add_flag("--writemap", options->write_map,
               "LMDB's MDB_WRITEMAP: write pages straight into the memory map. The disk blocks of "
               "each write are reserved first (posix_fallocate: the pages in use and 256 MiB "
               "past them), so a full disk is an error, not a crash; the file is cut back to its "
               "pages at the end");
}

void AddAccelOptions(CLI::App& cmd, AccelOptions* options) {
  AddAccelOption(cmd, &options->accel,
                 "Ray casting in a room: embree (BVH built at each load; in a trace, a visit of a "
                 "few photons reads the room's stored grid instead) or grid (the paper's uniform "
                 "grid, stored by generate/reindex, for every visit)");
  cmd.add_option("--cache-mb", options->cache_mb,
                 "Keep loaded rooms in memory up to this many MiB, least recently used evicted "
                 "(0: load the room at every visit, as the paper)")
      ->capture_default_str()
      ->check(NumberAbove(0, /*inclusive=*/true));
}

CLI::Option* AddAccelOption(CLI::App& cmd, AccelKind* accel, const std::string& use) {
  return AddChoiceOption(cmd, "--accel", accel, AccelChoices(), use, AccelKindName(*accel));
}

void AddEstimateOptions(CLI::App& cmd, uint32_t* k, float* max_radius,
                        const std::string& names_radius) {
  *k = kDefaultEstimateK;
  *max_radius = kDefaultMaxRadius;
  cmd.add_option("--k", *k, "Photons per estimate, at most (the k nearest)")
      ->capture_default_str()
      ->check(IntegerBetween(1, kMaxIrradianceK));
  cmd.add_option(names_radius, *max_radius,
                 "Largest search radius of an estimate, metres: fewer than --k photons within it "
                 "make the estimate over this disc (0.5 m is what docs/accuracy.md recommends "
                 "for a building)")
      ->capture_default_str()
      ->check(NumberAbove(0, false, 1e6));
}

CLI::Option* AddDatabaseArgument(CLI::App& cmd, std::string* path, const std::string& what) {
  return cmd.add_option("DB", *path, what)->required();
}

}  // namespace cellar
