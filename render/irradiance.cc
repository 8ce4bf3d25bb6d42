#include "render/irradiance.h"

#include <cmath>

#include "base/math.h"

namespace cellar {

const char* IrradianceFilterName(IrradianceFilter filter) {
  switch (filter) {
    case IrradianceFilter::kConstant:
      return "constant";
    case IrradianceFilter::kCone:
      return "cone";
    case IrradianceFilter::kEpanechnikov:
      return "epanechnikov";
  }
  return "?";
}

Status ParseIrradianceFilter(const std::string& name, IrradianceFilter* filter) {
  for (IrradianceFilter f :
       {IrradianceFilter::kConstant, IrradianceFilter::kCone, IrradianceFilter::kEpanechnikov}) {
    if (name == IrradianceFilterName(f)) {
      *filter = f;
      return Status::OK();
    }
  }
  return Status::InvalidArgument("--filter takes constant, cone or epanechnikov, not '" + name +
                                 "'");
}

float IrradianceKernel(IrradianceFilter filter, float d2, float r2) {
  if (!(d2 <= r2) || !(r2 > 0)) return 0;
  const float disc = kPiF * r2;
  switch (filter) {
    case IrradianceFilter::kConstant:
      return 1.0f / disc;
    case IrradianceFilter::kCone:
      return 3.0f * (1.0f - std::sqrt(d2 / r2)) / disc;
    case IrradianceFilter::kEpanechnikov:
      return 2.0f * (1.0f - d2 / r2) / disc;
  }
  return 0;
}

Status CheckIrradianceOptions(const IrradianceOptions& o) {
  if (o.k == 0 || o.k > kMaxIrradianceK) {
    return Status::InvalidArgument("--k must be in [1, " + std::to_string(kMaxIrradianceK) +
                                   "], not " + std::to_string(o.k));
  }
  if (!(o.max_radius > 0) || !std::isfinite(o.max_radius)) {
    return Status::InvalidArgument("--max-radius must be a positive number of metres, not " +
                                   std::to_string(o.max_radius));
  }
  return Status::OK();
}

IrradianceEstimator::IrradianceEstimator(const IrradianceOptions& options)
    : options_(options), found_(options.k) {}

Irradiance IrradianceEstimator::Estimate(const PhotonMap& map, Vec3f position, Vec3f normal) {
  Irradiance e;
  e.radius = options_.max_radius;
  if (map.size() == 0) return e;
  PhotonQuery q;
  q.position = position;
  q.normal = normal;
  q.max_radius = options_.max_radius;
  q.k = options_.k;
  q.min_bounce = 0;
  q.min_normal_cos = options_.min_normal_cos;
  float radius2 = 0;
  const size_t n = map.FindNearest(q, found_.data(), &radius2);
  e.photons = uint32_t(n);
  e.radius = std::sqrt(radius2);
  if (n == 0 || !(radius2 > 0)) return e;
  const PhotonNode* nodes = map.nodes();
  for (size_t i = 0; i < n; ++i) {
    AddPhotonPower(nodes[found_[i].index],
                   IrradianceKernel(options_.filter, found_[i].distance2, radius2), &e);
  }
  e.total = e.direct + e.indirect;
  return e;
}

}  // namespace cellar
