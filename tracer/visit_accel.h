// How a room visit casts its rays: through the room's stored uniform grid, or through an Embree
// BVH made by one of two builders, chosen from the visit's photons and the room's size.
//
// The choice is a pure function of durable state (the `--accel` option, whether the room has a
// grid, the visit's photon count, the room's triangles), so that a resumed run casts every ray
// through the structure an uninterrupted one would: the structures may disagree on a hit in the
// last bits (docs/architecture.md).
//
// Thread safety: pure functions. Internal to tracer/.
#pragma once

#include <cstddef>
#include <cstdint>

#include "accel/room_accel.h"
#include "accel/room_accel_loader.h"
#include "accel/room_cache.h"

namespace cellar {

// Impacts a photon's path stores, on average (2.9 to 3.3 on the presets): the expected impacts
// of a visit, against which a structure's cost per triangle is weighed.
inline constexpr double kImpactsPerPhoton = 3.0;
// Under this many expected impacts per triangle a visit's BVH comes from Embree's Morton builder
// (faster to build, slower rays) instead of its SAH builder: what the Morton build saves per
// triangle pays for what its rays cost per impact near this bound on the presets' rooms.
// Measured by bench/bench_tracer (BM_BuildBvh, BM_RawEmbree against BM_RawEmbreeFastBuild) and,
// as whole traces, by bench/ab-trace (docs/results.md, "Room loads").
inline constexpr double kFastBuildImpactsPerTriangle = 0.5;
// Under this many expected impacts per triangle (with `--accel embree`) a visit reads the room's
// stored grid rather than build a BVH: a grid is decoded, never built, and its slower rays do not
// matter for so few photons (most of a trace's tail). Measured as whole traces by bench/ab-trace
// (docs/design-measurements.md, "What was tried and did not pay").
inline constexpr double kGridImpactsPerTriangle = 0.1;

struct VisitAccel {
  AccelKind kind = AccelKind::kEmbree;
  BvhBuild build = BvhBuild::kFastTraversal;  // when kind is kEmbree
  bool operator==(const VisitAccel&) const = default;
};

// The Embree builder for a visit of `photons` photons in a room of `triangles` triangles.
BvhBuild ChooseBvhBuild(uint64_t photons, size_t triangles);

// The structure of a visit: with `option` kGrid, always the grid; with kEmbree, the grid when the
// room has one and the visit's expected impacts per triangle are under kGridImpactsPerTriangle,
// else a BVH from ChooseBvhBuild.
VisitAccel ChooseVisitAccel(AccelKind option, bool has_grid, uint64_t photons, size_t triangles);

// The structure a loaded room carries.
inline VisitAccel AccelOf(const LoadedRoomGeometry& g) { return {g.kind, g.build}; }

}  // namespace cellar
