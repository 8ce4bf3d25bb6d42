// Furniture: tessellated pieces built from RoomBuilder primitives.
//
// Every piece is modeled in its own Frame: local x across its width [0, size.x], y from its back
// (0, the side that goes against a wall) to its front [0, size.y], z up from its base [0, size.z].
// A piece stays inside that box, so FloorSpace can place it by its size alone. Seated pieces face
// +y (a chair's sitter looks towards +y). Pieces draw their variations (colours, book widths)
// from `rng`; their triangle counts do not depend on it, so a building's counts do not depend on
// its seed.
#pragma once

#include <cstdint>

#include "modeler/palette.h"
#include "base/split_mix64.h"
#include "modeler/room_builder.h"

namespace cellar {

// --- Seating and tables --------------------------------------------------------------------------

inline constexpr Vec3d kChairSize{0.46, 0.50, 0.90};
void AddChair(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

inline constexpr Vec3d kOfficeChairSize{0.64, 0.64, 1.05};
void AddOfficeChair(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

// A table with four cylindrical legs and an apron.
void AddTable(RoomBuilder& b, const Frame& f, Vec3d size, uint16_t material);

inline constexpr Vec3d kSofaSize{2.0, 0.86, 0.80};
void AddSofa(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

inline constexpr Vec3d kBenchSize{1.6, 0.42, 0.46};
void AddBench(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

// --- Work
// ------------------------------------------------------------------------------------------

// A desk against the wall with its office chair in front, a monitor, keyboard, mouse, desk lamp,
// mug and papers.
inline constexpr Vec3d kWorkstationSize{1.60, 1.45, 1.25};
void AddWorkstation(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

// A reading table with two chairs on each long side, two desk lamps and a few books.
inline constexpr Vec3d kReadingTableSize{2.0, 2.1, 1.25};
void AddReadingTable(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

// A meeting table for `chairs_per_side` chairs on each long side and one at each end.
Vec3d ConferenceTableSize(int chairs_per_side);
void AddConferenceTable(RoomBuilder& b, const Frame& f, int chairs_per_side, const Palette& p,
                        SplitMix64& rng);

inline constexpr Vec3d kDeskLampSize{0.40, 0.20, 0.46};
void AddDeskLamp(RoomBuilder& b, const Frame& f, const Palette& p);

// --- Storage
// ---------------------------------------------------------------------------------------

struct BookshelfSpec {
  double width = 1.0, depth = 0.32, height = 2.0;
  int boards = 5;  // levels that carry books
  int books = 0;   // spread over the levels; at most BookshelfCapacity(spec)
};
int BookshelfCapacity(const BookshelfSpec& spec);
// Triangles of the carcass alone (every book adds 12).
int BookshelfFrameTriangles(const BookshelfSpec& spec);
void AddBookshelf(RoomBuilder& b, const Frame& f, const BookshelfSpec& spec, const Palette& p,
                  SplitMix64& rng);

inline constexpr Vec3d kFilingCabinetSize{0.47, 0.62, 1.32};
void AddFilingCabinet(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kLowCabinetSize{1.2, 0.46, 0.86};
void AddLowCabinet(RoomBuilder& b, const Frame& f, const Palette& p);

// --- Fittings and small things
// ---------------------------------------------------------------------

// Mounted 12 cm above the floor, 5 cm off the wall: place with z0 = 0.12, off_wall = 0.05.
Vec3d RadiatorSize(double width);
void AddRadiator(RoomBuilder& b, const Frame& f, double width, const Palette& p);

// Wall-mounted: place with z0 ~ 0.9.
inline constexpr Vec3d kWhiteboardSize{1.6, 0.06, 1.1};
void AddWhiteboard(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kNoticeBoardSize{1.2, 0.04, 0.8};
void AddNoticeBoard(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

// A framed wall mirror (MaterialKind::kMirror pane); place with z0 ~ 1.0.
inline constexpr Vec3d kMirrorSize{0.7, 0.04, 1.0};
void AddMirror(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kPlantSize{0.50, 0.50, 1.30};
void AddPlant(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

inline constexpr Vec3d kFloorLampSize{0.44, 0.44, 1.70};
void AddFloorLamp(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kCoatStandSize{0.50, 0.50, 1.80};
void AddCoatStand(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kTrashBinSize{0.30, 0.30, 0.36};
void AddTrashBin(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kFireExtinguisherSize{0.24, 0.24, 0.64};
void AddFireExtinguisher(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kGlobeSize{0.62, 0.62, 1.16};
void AddGlobe(RoomBuilder& b, const Frame& f, const Palette& p);

inline constexpr Vec3d kCoffeeTableSize{1.0, 0.56, 0.44};
void AddCoffeeTable(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng);

}  // namespace cellar
