#include "modeler/generate.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "modeler/building_writer.h"
#include "modeler/presets.h"

namespace cellar {

const std::vector<std::string>& PresetNames() {
  static const std::vector<std::string> names = {"lshape", "box", "two-rooms", "two-rooms-merged"};
  return names;
}

Status Generate(const GenerateOptions& options, BuildingDb* db, const GenerateProgress& progress) {
  const std::vector<std::string>& names = PresetNames();
  if (std::find(names.begin(), names.end(), options.preset) == names.end()) {
    std::string known;
    for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
    return Status::InvalidArgument("unknown preset '" + options.preset + "' (known: " + known +
                                   ")");
  }
  {
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db->env().BeginRead(&txn));
    BuildingMeta existing;
    Status s = ReadBuildingMeta(txn, db->tables(), &existing);
    if (s.ok()) {
      return Status::InvalidArgument(db->path() + ": already holds a building ('" +
                                     existing.generator + "')");
    }
    if (!s.IsNotFound()) return s;
  }

  nlohmann::json params = {{"preset", options.preset}, {"seed", options.seed}};
  BuildingWriter writer(db, 0, progress);
  PresetResult result;
  if (options.preset == "lshape") {
    const uint32_t floors = options.floors == 0 ? kLShapeDefaultFloors : options.floors;
    if (floors > kLShapeMaxFloors) {
      return Status::InvalidArgument("lshape: " + std::to_string(floors) +
                                     " floors requested, at most " +
                                     std::to_string(kLShapeMaxFloors));
    }
    params["floors"] = floors;
    CELLAR_RETURN_IF_ERROR(GenerateLShape(options.seed, floors, &writer, &result));
  } else if (options.preset == "box") {
    CELLAR_RETURN_IF_ERROR(GenerateBox(&writer, &result));
  } else {
    CELLAR_RETURN_IF_ERROR(
        GenerateTwoRooms(options.preset == "two-rooms-merged", &writer, &result));
  }
  // nlohmann::json keeps object keys sorted, so the text is the same for the same options.
  return writer.Finish(options.preset, params.dump(), options.seed, result.floors, result.views);
}

}  // namespace cellar
