// Reading IFC files (STEP, IFC 2x3 and IFC4) through IFC++ (libifcplusplus-dev) and the Carve
// geometry it builds: each product's triangles in world coordinates, its class, Name and storey.
// It is how `cellar import` reads IFC4, which Assimp 5.2.5 reads only as far as its entities are
// 2x3's (modeler/import_model.h).
//
// IFC++'s headers put `using std::shared_ptr` and friends in the global namespace and throw
// (std::exception, carve::exception and its own): they are included by ifc_reader.cc only, and
// nothing they throw leaves ReadIfcProducts. Their classes change layout with ENABLE_OPENMP (a
// lock member in StatusCallback): Debian's libIfcPlusPlus is built without it (it links no
// libgomp), and so is this file, which must not define it.
//
// Thread safety: ReadIfcProducts may be called from any thread; calls convert geometry one at a
// time, under a lock of their own (Carve's epsilon is a process-wide setting that the conversion
// sets from each model's units).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/vec.h"

namespace cellar {

// One product with a body: its triangles (metres, z up as IFC has it) and each one's colour.
struct IfcProductTriangles {
  std::string ifc_class;  // "IfcSpace", "IfcDoor", "IfcWallStandardCase", ...
  std::string name;       // the entity's Name, empty when it has none
  int storey = -1;        // index into IfcModelTriangles::storeys of the storey above it, or -1
  std::vector<std::array<Vec3d, 3>> triangles;
  std::vector<uint32_t> colour;  // per triangle: index into IfcModelTriangles::colours
};

struct IfcSurfaceColour {
  std::string name;  // the IfcSurfaceStyle's Name, or "IfcSurfaceStyle #<id>", or "default"
  Vec3f diffuse;
};

struct IfcModelTriangles {
  std::string schema;                // as the file's FILE_SCHEMA says: "IFC2X3", "IFC4", ...
  std::vector<std::string> storeys;  // IfcBuildingStorey Names, in the order met
  std::vector<IfcProductTriangles> products;
  std::vector<IfcSurfaceColour> colours;  // colours[0] is "default" (0.6 grey)
  // IfcOpeningElement entities: IFC++ subtracts them from the walls they void and gives them no
  // triangles of their own.
  uint64_t opening_elements = 0;
  // One line each: a product whose geometry IFC++ could not build ("IfcWall #12 'W': ...").
  std::vector<std::string> problems;
};

// The schema a STEP file's header names in FILE_SCHEMA (upper case, "IFC4", "IFC2X3"), or empty
// when the file cannot be read or its first bytes are no ISO-10303-21 header.
std::string StepFileSchema(const std::string& file);

// Reads `file` into `model`. Errors (InvalidArgument): "FILE: cannot read: ...", "FILE: not a
// model Cellar can read (...)" for a file that is not STEP, is cut short (no END-ISO-10303-21 at
// its end) or that IFC++ refuses (its first error message), "FILE: ... (no product with geometry)".
Status ReadIfcProducts(const std::string& file, IfcModelTriangles* model);

}  // namespace cellar
