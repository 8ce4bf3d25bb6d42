#include "cli/digest_command.h"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "schema/building_db.h"
#include "schema/digest.h"

namespace cellar {

void SetupDigestCommand(CLI::App& app) {
  auto o = std::make_shared<DigestCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "digest",
      "One hash of the impacts and photon maps in canonical order: equal for equal "
      "results, however the trace was run or interrupted");
  AddDatabaseArgument(*cmd, &o->db);
  cmd->add_flag("--json", o->json, "Print JSON");
  cmd->callback([o] { ExitWith(RunDigestCommand(*o)); });
}

int RunDigestCommand(const DigestCommandOptions& a) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(a.db, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  BuildingDigest d;
  s = ComputeDigest(*db, &d);
  if (!s.ok()) return Fail(s);
  if (a.json) {
    char impacts[20], maps[20];
    std::snprintf(impacts, sizeof impacts, "%016llx", (unsigned long long)d.impacts);
    std::snprintf(maps, sizeof maps, "%016llx", (unsigned long long)d.maps);
    nlohmann::json j = {{"digest", d.ToString()},
                        {"impacts", impacts},
                        {"maps", maps},
                        {"impact_count", d.impact_count},
                        {"map_count", d.map_count},
                        {"map_photons", d.map_photons}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s  %s impacts, %s photon maps (%s photons)\n", d.ToString().c_str(),
                Thousands(d.impact_count).c_str(), Thousands(d.map_count).c_str(),
                Thousands(d.map_photons).c_str());
  }
  return kExitSuccess;
}

}  // namespace cellar
