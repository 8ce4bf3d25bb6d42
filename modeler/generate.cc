#include "modeler/generate.h"

#include <sys/statvfs.h>

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "modeler/building_writer.h"
#include "modeler/presets.h"

namespace cellar {
namespace {

// The presets built from a StackedPlan.
struct StackedPreset {
  const char* name;
  uint32_t default_floors, max_floors;
  Status (*make_plan)(uint32_t floors, StackedPlan* plan);
};
constexpr StackedPreset kStackedPresets[] = {
    {"zbuilding", kZBuildingDefaultFloors, kZBuildingMaxFloors, MakeZBuildingPlan},
    {"octagon", kOctagonDefaultFloors, kOctagonMaxFloors, MakeOctagonPlan},
    {"tower", kTowerDefaultFloors, kTowerMaxFloors, MakeTowerPlan},
};

const StackedPreset* FindStacked(const std::string& name) {
  for (const StackedPreset& p : kStackedPresets) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

Status CheckKnown(const std::string& preset) {
  const std::vector<std::string>& names = PresetNames();
  if (std::find(names.begin(), names.end(), preset) != names.end()) return Status::OK();
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  return Status::InvalidArgument("unknown preset '" + preset + "' (known: " + known + ")");
}

// The floor count asked for, or the preset's default; InvalidArgument above `max_floors`.
Status ChooseFloors(const GenerateOptions& o, uint32_t default_floors, uint32_t max_floors,
                    uint32_t* floors) {
  *floors = o.floors == 0 ? default_floors : o.floors;
  if (*floors > max_floors) {
    return Status::InvalidArgument(o.preset + ": " + std::to_string(*floors) +
                                   " floors requested, at most " + std::to_string(max_floors));
  }
  return Status::OK();
}

Status StatvfsFreeBytes(const std::string& dir, uint64_t* free_bytes) {
  struct statvfs vfs;
  if (::statvfs(dir.c_str(), &vfs) != 0) {
    return Status::IOError("statvfs " + dir + ": cannot read the free disk space");
  }
  *free_bytes = uint64_t(vfs.f_bavail) * vfs.f_frsize;
  return Status::OK();
}

std::string Gigabytes(uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f GB", double(bytes) / 1e9);
  return buf;
}

}  // namespace

const std::vector<std::string>& PresetNames() {
  static const std::vector<std::string> names = {
      "lshape", "box", "two-rooms", "two-rooms-merged", "zbuilding", "octagon", "tower", "sphere"};
  return names;
}

Status EstimateDatabaseBytes(const GenerateOptions& options, uint64_t* bytes) {
  CELLAR_RETURN_IF_ERROR(CheckKnown(options.preset));
  if (const StackedPreset* sp = FindStacked(options.preset)) {
    uint32_t floors;
    CELLAR_RETURN_IF_ERROR(ChooseFloors(options, sp->default_floors, sp->max_floors, &floors));
    StackedPlan plan;
    CELLAR_RETURN_IF_ERROR(sp->make_plan(floors, &plan));
    *bytes = uint64_t(double(plan.PlannedTriangles()) *
                      (plan.bytes_per_triangle + options.extra_bytes_per_triangle));
  } else if (options.preset == "lshape") {
    uint32_t floors;
    CELLAR_RETURN_IF_ERROR(ChooseFloors(options, kLShapeDefaultFloors, kLShapeMaxFloors, &floors));
    // Two floors hold the paper's figure; other floors add or take away an upper floor each.
    const int64_t triangles =
        336'500 + (int64_t(floors) - 2) * int64_t(kLShapeTrianglesPerUpperFloor);
    *bytes =
        uint64_t(double(triangles) * (kLShapeBytesPerTriangle + options.extra_bytes_per_triangle));
  } else {
    *bytes = uint64_t(1) << 20;  // a room or two
  }
  return Status::OK();
}

Status Generate(const GenerateOptions& options, BuildingDb* db, const GenerateProgress& progress) {
  CELLAR_RETURN_IF_ERROR(CheckKnown(options.preset));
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

  if ((options.albedo || options.light_offset) && options.preset != "sphere") {
    return Status::InvalidArgument(
        "--albedo and --light-offset apply to the sphere preset only, not " + options.preset);
  }
  nlohmann::json params = {{"preset", options.preset}, {"seed", options.seed}};
  const float sphere_albedo = options.albedo.value_or(kSphereDefaultAlbedo);
  const double sphere_light_offset = options.light_offset.value_or(0.0);
  if (options.preset == "sphere") {
    params["albedo"] = sphere_albedo;
    params["light_offset"] = sphere_light_offset;
  }
  const StackedPreset* stacked = FindStacked(options.preset);
  uint32_t floors = 1;
  StackedPlan plan;
  if (stacked) {
    CELLAR_RETURN_IF_ERROR(
        ChooseFloors(options, stacked->default_floors, stacked->max_floors, &floors));
    CELLAR_RETURN_IF_ERROR(stacked->make_plan(floors, &plan));
    params["floors"] = floors;
  } else if (options.preset == "lshape") {
    CELLAR_RETURN_IF_ERROR(ChooseFloors(options, kLShapeDefaultFloors, kLShapeMaxFloors, &floors));
    params["floors"] = floors;
  }

  // Refuse, before writing anything, a building the disk cannot hold.
  uint64_t needed = 0, free_bytes = 0;
  CELLAR_RETURN_IF_ERROR(EstimateDatabaseBytes(options, &needed));
  CELLAR_RETURN_IF_ERROR(options.free_space ? options.free_space(db->path(), &free_bytes)
                                            : StatvfsFreeBytes(db->path(), &free_bytes));
  if (needed > free_bytes) {
    const std::string what = params.contains("floors")
                                 ? options.preset + " --floors " + std::to_string(floors)
                                 : options.preset;
    return Status::NoSpace(what + " needs about " + Gigabytes(needed) + ", only " +
                           Gigabytes(free_bytes) + " free on " + db->path());
  }

  BuildingWriter writer(db, 0, progress);
  PresetResult result;
  if (stacked) {
    const int threads = options.threads > 0
                            ? options.threads
                            : int(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
    CELLAR_RETURN_IF_ERROR(GenerateStacked(plan, options.seed, threads, &writer, &result));
  } else if (options.preset == "lshape") {
    CELLAR_RETURN_IF_ERROR(GenerateLShape(options.seed, floors, &writer, &result));
  } else if (options.preset == "box") {
    CELLAR_RETURN_IF_ERROR(GenerateBox(&writer, &result));
  } else if (options.preset == "sphere") {
    CELLAR_RETURN_IF_ERROR(GenerateSphere(sphere_albedo, sphere_light_offset, &writer, &result));
  } else {
    CELLAR_RETURN_IF_ERROR(
        GenerateTwoRooms(options.preset == "two-rooms-merged", &writer, &result));
  }
  // nlohmann::json keeps object keys sorted, so the text is the same for the same options.
  return writer.Finish(options.preset, params.dump(), options.seed, result.floors, result.views);
}


struct PresetRooms::Impl {
  StackedPlan plan;
  uint64_t seed = 1;
};

PresetRooms::PresetRooms(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PresetRooms::~PresetRooms() = default;

Status PresetRooms::Plan(const GenerateOptions& options, std::unique_ptr<PresetRooms>* out) {
  CELLAR_RETURN_IF_ERROR(CheckKnown(options.preset));
  const StackedPreset* sp = FindStacked(options.preset);
  if (sp == nullptr) {
    return Status::InvalidArgument("preset '" + options.preset +
                                   "' is not built from a floor plan (zbuilding, octagon, tower)");
  }
  uint32_t floors;
  CELLAR_RETURN_IF_ERROR(ChooseFloors(options, sp->default_floors, sp->max_floors, &floors));
  auto impl = std::make_unique<Impl>();
  CELLAR_RETURN_IF_ERROR(sp->make_plan(floors, &impl->plan));
  impl->seed = options.seed;
  std::unique_ptr<PresetRooms> rooms(new PresetRooms(std::move(impl)));
  const StackedPlan& plan = rooms->impl_->plan;
  for (uint32_t f = 0; f < plan.floors; ++f) {
    const std::vector<PlannedRoom>& on_floor = plan.PlanOf(f).rooms();
    for (uint32_t i = 0; i < on_floor.size(); ++i) {
      rooms->rooms_.push_back(Entry{plan.FirstRoomOf(f) + i, f, on_floor[i].name});
    }
  }
  *out = std::move(rooms);
  return Status::OK();
}

Status PresetRooms::Find(uint32_t floor, const std::string& name, uint32_t* id) const {
  for (const Entry& e : rooms_) {
    if (e.floor == floor && e.name == name) {
      *id = e.id;
      return Status::OK();
    }
  }
  return Status::NotFound("no room '" + name + "' on floor " + std::to_string(floor));
}

Status PresetRooms::Build(uint32_t id, Room* out) const {
  if (id >= rooms_.size()) {
    return Status::InvalidArgument("room " + std::to_string(id) + " is not in the plan (" +
                                   std::to_string(rooms_.size()) + " rooms)");
  }
  return BuildPlannedRoom(impl_->plan, id, impl_->seed, out);
}

}  // namespace cellar
