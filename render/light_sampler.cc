#include "render/light_sampler.h"

#include <utility>

namespace cellar {
namespace {

float Sum(Vec3f v) { return v.x + v.y + v.z; }

}  // namespace

float LightSampler::Estimate(const ShadingLight& l, Vec3f x, Vec3f n) {
  if (!l.rect) {
    const Vec3f to = l.position - x;
    const float d2 = Dot(to, to);
    if (!(d2 > 1e-12f)) return 0;
    const float c = Dot(n, to);
    return c > 0 ? Sum(l.scale) * c / (d2 * std::sqrt(d2)) : 0;
  }
  // Behind the panel's plane: no point of it emits toward x.
  if (!(Dot(l.normal, x - l.position) > 0)) return 0;
  // Wholly behind the surface's plane (a rectangle is convex: some corner is in front when any
  // point is): it cannot light x.
  const Vec3f corners[4] = {l.position, l.position + l.edge_u, l.position + l.edge_v,
                            l.position + l.edge_u + l.edge_v};
  bool front = false;
  for (Vec3f c : corners) front |= Dot(n, c - x) > 0;
  if (!front) return 0;
  const Vec3f centre = l.position + (l.edge_u + l.edge_v) * 0.5f;
  const Vec3f to = centre - x;
  const float area = Length(Cross(l.edge_u, l.edge_v));
  const float d2 = std::max(Dot(to, to), std::max(area, 1e-6f));
  const float d = std::sqrt(d2);
  const float cos_surface = std::max(Dot(n, to) / d, 0.1f);
  const float cos_light = std::max(-Dot(l.normal, to) / d, 0.1f);
  return Sum(l.scale) * cos_surface * cos_light / d2;
}

void LightSampler::Reset(std::vector<ShadingLight> lights, Vec3f lo, Vec3f hi,
                         uint32_t rays_per_hit) {
  lights_ = std::move(lights);
  rays_per_hit_ = rays_per_hit;
  every_light_ = rays_per_hit == 0 || lights_.size() <= rays_per_hit;
  per_hit_ = !every_light_ && lights_.size() <= kLightsEstimatedPerHit;
  cdf_.clear();
  if (every_light_ || per_hit_) return;
  cdf_.reserve(lights_.size());
  double sum = 0;
  for (const ShadingLight& l : lights_) {
    Vec3f at = l.position;
    bool any_in_front = true;
    if (l.rect) {
      at = l.position + (l.edge_u + l.edge_v) * 0.5f;
      any_in_front = false;
      for (int k = 0; k < 8; ++k) {
        const Vec3f c{(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z};
        any_in_front |= Dot(l.normal, c - l.position) > 0;
      }
    }
    // Squared distance from the light to the room's box.
    float d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const float e = std::max({lo[a] - at[a], 0.0f, at[a] - hi[a]});
      d2 += e * e;
    }
    d2 = std::max(d2, kNearDistance * kNearDistance);
    const float w = any_in_front ? Sum(l.scale) / d2 : 0.0f;
    sum += double(std::max(w, 0.0f));
    cdf_.push_back(sum);
  }
}

}  // namespace cellar
