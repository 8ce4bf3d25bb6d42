// ExportObj: a building (or one room) as a Wavefront OBJ file with its MTL beside it.
//
// The OBJ holds world coordinates (each room's origin plus its local vertices, added in double),
// one group `g room_<id>_<name>` per room with its surface triangles, and one group
// `g portal_<room>_to_<neighbour>` per portal. Face winding is kept, so OBJ normals face the way
// the room's triangles do (into the room for walls). Materials become `newmtl` entries (Kd =
// albedo; mirrors: Ks = reflectance and illum 3; light panels: Ke = emitted radiance), shared by
// name across rooms; every light is a comment line with its kind, world position and RGB power in
// watts. Rooms are read and written one at a time, so the building is never all in memory.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct ObjExportSummary {
  uint64_t rooms = 0;
  uint64_t triangles = 0;         // surface triangles written (portals excluded)
  uint64_t portal_triangles = 0;  // written in the portal groups
  uint64_t lights = 0;
};

// Writes `obj_path` and, beside it, the same name with the extension ".mtl", each through an
// OutputFile (engine/output_file.h): both are opened before any room is read, and both replace
// their destinations only once both are written, so a failure leaves the files as they were.
// `room` limits the export to one room (NotFound "room N does not exist" when absent). A file
// that cannot be written fails with IOError naming it; InvalidArgument when `obj_path` ends in
// ".mtl" (the two would be one file). *summary (when not null) receives what was written.
Status ExportObj(BuildingDb& db, const std::string& obj_path, std::optional<uint32_t> room,
                 ObjExportSummary* summary);

}  // namespace cellar
