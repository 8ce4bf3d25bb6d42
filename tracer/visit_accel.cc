#include "tracer/visit_accel.h"

namespace cellar {

BvhBuild ChooseBvhBuild(uint64_t photons, size_t triangles) {
  return kImpactsPerPhoton * double(photons) < kFastBuildImpactsPerTriangle * double(triangles)
             ? BvhBuild::kFastBuild
             : BvhBuild::kFastTraversal;
}

VisitAccel ChooseVisitAccel(AccelKind option, bool has_grid, uint64_t photons, size_t triangles) {
  if (option == AccelKind::kGrid) return {AccelKind::kGrid, BvhBuild::kFastTraversal};
  if (has_grid &&
      kImpactsPerPhoton * double(photons) < kGridImpactsPerTriangle * double(triangles)) {
    return {AccelKind::kGrid, BvhBuild::kFastTraversal};
  }
  return {AccelKind::kEmbree, ChooseBvhBuild(photons, triangles)};
}

}  // namespace cellar
