#include "cli/verify_command.h"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "audit/verify.h"
#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "schema/building_db.h"

namespace cellar {

void SetupVerifyCommand(CLI::App& app) {
  auto o = std::make_shared<VerifyCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "Check every record: checksums, decoding, NaN, bounds, kd-trees, portals and the path "
      "ledger (read-only; works while a trace runs). Exit code 1 when a problem is found");
  AddDatabaseArgument(*cmd, &o->db);
  cmd->add_flag("--json", o->json, "Print JSON");
  cmd->callback([o] { ExitWith(RunVerifyCommand(*o)); });
}

int RunVerifyCommand(const VerifyCommandOptions& a) {
  using nlohmann::json;
  const std::string& path = a.db;
  // Read-only: one snapshot, so it works beside a running trace. Without readahead: the verifier
  // asks for the values it checks ahead of its checks (audit/verify.cc, ForEach).
  std::unique_ptr<BuildingDb> db;
  Status s =
      BuildingDb::Open(path, BuildingOpenOptions{.read_only = true, .no_readahead = true}, &db);
  if (!s.ok()) return Fail(s);
  VerifyReport report;
  s = VerifyBuilding(*db, &report);
  if (!s.ok()) return Fail(s);
  if (a.json) {
    json problems = json::array();
    for (const VerifyProblem& p : report.problems) {
      problems.push_back({{"table", p.table}, {"where", p.where}, {"problem", p.what}});
    }
    json j = {{"path", path},
              {"ok", report.ok()},
              {"records", report.records},
              {"rooms", report.rooms},
              {"impacts", report.impacts},
              {"pending_photons", report.pending_photons},
              {"maps", report.maps},
              {"map_photons", report.map_photons},
              {"traced", report.traced},
              {"problems", problems}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    for (const VerifyProblem& p : report.problems) std::printf("%s\n", p.ToString().c_str());
    std::printf(
        "verify %s: %s records, %s rooms, %s impacts, %s photons waiting, %s maps: %s\n",
        path.c_str(), Thousands(report.records).c_str(), Thousands(report.rooms).c_str(),
        Thousands(report.impacts).c_str(), Thousands(report.pending_photons).c_str(),
        Thousands(report.maps).c_str(),
        report.ok() ? "no problems" : (Thousands(report.problems.size()) + " problems").c_str());
  }
  return report.ok() ? kExitSuccess : kExitFailure;
}

}  // namespace cellar
