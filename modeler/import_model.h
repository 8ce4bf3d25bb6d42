// Importing a building from a model file (IFC 2x3 and IFC4, OBJ, glTF 2.0 and the other formats
// Assimp reads) into a new database, room by room like Generate.
//
// Readers: IFC files whose FILE_SCHEMA is not IFC2X3 (IFC4, IFC4X...) are read through IFC++
// (modeler/ifc_reader.h); IFC 2x3 and every other format through Assimp, unless
// ImportOptions::ifc_reader says "ifcplusplus". Assimp 5.2.5 reads an IFC4 file only as far as its
// entities are 2x3's and crashes on IFC4's own (an IfcTriangulatedFaceSet); IFC++ gives the Duplex
// in 2x3 the same rooms, portals and windows as Assimp (docs/tutorial.md). Both readers give the
// same pieces (a product's triangles, its class, Name and storey), used alike below.
//
// Where the rooms come from, in this order:
//   1. IFC: each IfcSpace is a room, its space solid the room's shell (faces named "floor", "wall"
//      and "ceiling" by their orientation). A door (IfcDoor) whose box meets the walls of two
//      spaces is a portal between them: the hole is cut in each space's wall and covered by portal
//      triangles; a photon crossing it continues from the matching hole of the other space (the
//      wall's thickness is jumped). A window (IfcWindow), or a door meeting one space only, is an
//      opening to the outside: a hole covered by triangles of material kind kOutside, through
//      which photons leave the building (counted as exited, apart from leaks). Storeys become
//      floors, numbered by height; IfcSpace names become room names. Furnishing elements go to
//      the space that holds the centre of their box.
//   2. Models whose nodes or groups are named by the convention (OBJ `g`/`o`, glTF node names):
//      `room:<name>` the closed shell of a room, `portal:<a>:<b>` portal triangles shared by rooms
//      a and b (their shells leave the hole), `window:<a>` an opening of room a to the outside;
//      every other node is furniture of the room holding the centre of its box. The groups of
//      `cellar export --obj` (room_<id>_<name>, portal_<id>_to_<id>) read back the same way.
//   3. Otherwise (or with ImportOptions::rooms "find", whatever the model names) the rooms are
//      found in the geometry (modeler/find_rooms.h): storeys from the floor slabs, rooms from a
//      grid cut of the structure above door heads, doors (portals) and windows or outer doors
//      (kOutside openings) where a cut at 1.1 m is open and the high one is not; each found room
//      a prism on its grid cells (walls within a cell of the model's, default albedos), named
//      "S<storey> room <k>", the model's triangles inside it its furniture; an IFC's doors and
//      windows close the envelope in the high cut only, its spaces and openings are not used.
//      ImportSummary::found says per storey what was found. When nothing is found the whole
//      model is taken as one room (refused unless closed); with "find", "FILE: no room found".
// Every room is checked closed (each edge of its shell, portals and windows included, shared by
// exactly two triangles, after T-junctions on the edges of cut walls are split); a room that is
// not, or a door that cannot be placed, is reported on a line of its own in ImportSummary and left
// out (its doors become wall), never silently dropped.
//
// Axes: models are read y-up (glTF's convention, Assimp's IFC output, the OBJ exporters'
// default) and turned z-up; ImportOptions::z_up reads a model that is z-up already. IFC read by
// IFC++ is z-up as the file has it (z_up does not apply). Units are metres (both readers convert
// IFC's units).
//
// Memory: the parser's own copy of the model plus the shells of all rooms (small); furniture is
// gathered one room at a time while the rooms are written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct ImportOptions {
  bool doors_open = true;  // false: doors stay closed (no portal; windows stay open)
  bool z_up = false;       // the model is z-up already
  // A file of lines `NAME = diffuse R G B`, `NAME = mirror R G B` or `NAME = outside`, '#'
  // comments: NAME is a material name of the model, a node (object) name, or one of the shell
  // faces "floor", "wall", "ceiling". Empty: none. Every NAME must name something.
  std::string materials_file;
  // "ceiling": one rectangular light per room, 2 cm under the centre of its largest ceiling
  // triangle, facing down, at most 0.6 x 0.6 m, `light_watts` radiant watts (white); "none".
  std::string lights = "ceiling";
  double light_watts = 5;
  // "auto": rooms from IfcSpace, else room groups, else found (case 3); "find": found, whatever
  // the model names. `cell`: the finder's grid, metres.
  std::string rooms = "auto";
  double cell = 0.05;
  // IFC files: "auto" (Assimp for IFC 2x3, IFC++ for the other schemas) or "ifcplusplus" (all).
  std::string ifc_reader = "auto";
};

struct ImportSummary {
  std::string rooms_from;  // "IfcSpace", "room groups", "found" or "whole model"
  // Found rooms: one line per storey (its height, rooms with their areas, doors, windows).
  std::vector<std::string> found;
  // Portals: pairs of rooms joined; windows and outer_doors (IFC doors meeting one space): the
  // openings to the outside.
  uint32_t rooms = 0, portals = 0, windows = 0, outer_doors = 0, floors = 0, lights = 0;
  uint64_t triangles = 0, furniture = 0;
  // One line each: what could not be used, naming the room or the entity.
  std::vector<std::string> problems;
};

// Reads `file` and writes its rooms, meta and a default view into `db` (created empty). Errors
// (InvalidArgument unless said): "FILE: cannot read ...", "FILE: not a model Cellar can read
// (...)", "FILE: no closed room (...)", "FILE: no room found (...)", "MATERIALS:LINE: ..." for the
// materials file. On failure what was written stays without meta; the caller removes the database.
Status ImportModel(const std::string& file, const ImportOptions& options, BuildingDb* db,
                   ImportSummary* summary);

}  // namespace cellar
