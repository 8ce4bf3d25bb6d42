// The options several `cellar` commands share, each registered here once so that it means one
// thing, with one range and one default, wherever it appears; and the checks every numeric and
// enumerated option goes through, so that a bad value is refused with one line that names it:
// "--width: 12.5 is not an integer", "--accel: 'bvh' is not one of embree, grid".
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "accel/room_accel_loader.h"
#include "engine/env.h"
#include "render/irradiance.h"
#include "schema/building_db.h"

namespace cellar {

// --- checks of numeric options -------------------------------------------------------------------

// A whole decimal number from lo to hi (an optional sign, digits, nothing else). Refuses "12.5"
// with "12.5 is not an integer" and "0" with "0 is not between 1 and 16384".
CLI::Validator IntegerBetween(int64_t lo, int64_t hi);

// A finite real number above `lo` (or at least `lo` when `inclusive`) and at most `hi`. Refuses
// "abc" with "abc is not a number" and "-1" with "-1 is not above 0" (or "not between").
CLI::Validator NumberAbove(double lo, bool inclusive = false,
                           double hi = std::numeric_limits<double>::max());
CLI::Validator NumberBetween(double lo, double hi);
// Any finite real number ("abc is not a number" otherwise), for an option whose range the
// command checks itself.
CLI::Validator FiniteNumber();
// A whole number from 0 to 2^64 - 1 (a seed).
CLI::Validator UnsignedInteger();

// --- enumerated options --------------------------------------------------------------------------

// The words of an enumerated option, each with the value it stands for, in the order the help
// lists them.
template <typename T>
using Choices = std::vector<std::pair<std::string, T>>;

// "a, b, c": the words of `choices`.
template <typename T>
std::string ChoiceList(const Choices<T>& choices) {
  std::string list;
  for (const auto& [word, value] : choices) list += (list.empty() ? "" : ", ") + word;
  return list;
}

// The check of an enumerated option: the word must be one of `choices` ("'x' is not one of a, b,
// c" otherwise), and CLI::CheckedTransformer turns it into its value, which CLI11 then stores.
// (CheckedTransformer alone would also take the values themselves, an enumeration's integers:
// the word check before it refuses them.)
template <typename T>
CLI::Validator ChoiceCheck(const Choices<T>& choices) {
  std::vector<std::string> words;
  for (const auto& [word, value] : choices) words.push_back(word);
  const CLI::Validator to_value = CLI::CheckedTransformer(choices);
  const std::string list = ChoiceList(choices);
  return CLI::Validator(
      [words, to_value, list](std::string& text) -> std::string {
        if (std::find(words.begin(), words.end(), text) == words.end()) {
          return "'" + text + "' is not one of " + list;
        }
        return to_value(text);
      },
      "");
}

// Registers an enumerated option `name` storing into *value (a T, or a std::optional<T> left
// unset when the option is not given). The help shows the words and, when `default_word` is not
// empty, the default.
template <typename T, typename Value>
CLI::Option* AddChoiceOption(CLI::App& cmd, const std::string& name, Value* value,
                             const Choices<T>& choices, const std::string& description,
                             const std::string& default_word = "") {
  std::string type;
  for (const auto& [word, v] : choices) type += (type.empty() ? "" : "|") + word;
  CLI::Option* option =
      cmd.add_option(name, *value, description)->type_name(type)->transform(ChoiceCheck(choices));
  if (!default_word.empty()) option->default_str(default_word);
  return option;
}

// The words of --accel, --sync, --filter, --direct, --impact-layout, --impact-blocks.
const Choices<AccelKind>& AccelChoices();
const Choices<SyncMode>& SyncChoices();
const Choices<IrradianceFilter>& FilterChoices();

// --- options shared by several commands ----------------------------------------------------------

// --threads: 0 for every core, or 1 to kMaxThreads. `what` says what the threads do.
inline constexpr int kMaxThreads = 1024;
CLI::Option* AddThreadsOption(CLI::App& cmd, int* threads, const std::string& what);

// --sync, --max-db-gb, --writemap: how a command that writes for long (trace, maps) opens the
// database.
struct StorageOptions {
  SyncMode sync = SyncMode::kOrdered;
  double max_db_gb = 0;  // 0: no limit but the disk
  bool write_map = false;
  bool no_readahead = false;  // set by a job that asks for its reads ahead (cellar maps), no flag
  // Sets o's sync, write_map, no_readahead and map bounds from these options.
  void ApplyTo(BuildingOpenOptions* o) const;
};
void AddStorageOptions(CLI::App& cmd, StorageOptions* options);

// Opens `path` as `storage` says for a long job that writes (trace, maps) and takes the job lock
// under the name `job` ("cellar trace"): a second job on the database is refused.
Status OpenForJob(const std::string& path, const StorageOptions& storage, const std::string& job,
                  std::unique_ptr<BuildingDb>* db);

// --accel (ray casting in a room) and --cache-mb (loaded rooms kept), for trace and render.
struct AccelOptions {
  AccelKind accel = AccelKind::kEmbree;
  double cache_mb = 0;  // 0: load the room at every visit, as the paper
  uint64_t cache_bytes() const { return uint64_t(cache_mb * double(1 << 20)); }
};
void AddAccelOptions(CLI::App& cmd, AccelOptions* options);
// --accel alone, for a command that casts rays only now and then (probe --direct rays); `use`
// says what for.
CLI::Option* AddAccelOption(CLI::App& cmd, AccelKind* accel, const std::string& use);

// --k and --max-radius: the photon-map estimate of render and probe, the same range and default
// for both. The default radius bound is the one docs/accuracy.md recommends for a building (its
// L-Shape rows: "radius bound 0.5 m" at every time budget).
inline constexpr uint32_t kDefaultEstimateK = 100;
inline constexpr float kDefaultMaxRadius = 0.5f;  // metres
// Sets *k and *max_radius to the defaults and registers the options; `names_radius` is
// "--max-radius" or, on render, "--max-radius,--radius" (its earlier name).
void AddEstimateOptions(CLI::App& cmd, uint32_t* k, float* max_radius,
                        const std::string& names_radius = "--max-radius");

// "Database directory": the positional DB of every command.
CLI::Option* AddDatabaseArgument(CLI::App& cmd, std::string* path,
                                 const std::string& what = "Database directory");

}  // namespace cellar
