// `cellar probe`: irradiance and illuminance at surface points, from a traced building's photon
// maps. Registered by main.cc through AddProbeCommand; the code is in probe_command.cc.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "render/probe.h"

namespace cellar {

struct ProbeArgs {
  std::string db;
  // The numeric options arrive as words, so that a malformed one gets the same one-line error
  // as every other bad input (CLI11's own conversion errors take two lines).
  std::string room_word, k_word = "100", max_radius_word = "0.5", min_normal_cos_word = "0.5",
                         light_samples_word = "16";
  uint32_t room = 0;                     // parsed from room_word by RunProbe
  std::vector<std::string> point_words;  // 6 per --point, checked by ParseProbePointArgs
  std::string points_file;
  std::vector<std::string> plane_words;  // 11, checked by ParseProbePlaneArgs
  std::string filter = "constant", direct = "photons", accel = "embree";
  ProbeOptions options;
  bool json = false;
};

// Adds the `probe` subcommand to `app`, filling *args when parsed; returns it.
CLI::App* AddProbeCommand(CLI::App* app, ProbeArgs* args);

// Runs the command: 0 on success, 1 after printing one line "cellar: ..." on stderr.
int RunProbe(ProbeArgs& args);

}  // namespace cellar
