// Which lights a shaded point casts its shadow rays to: every light, or a few chosen in proportion
// to an estimate of their contribution, so that a hit's cost does not grow with the lights the
// room sees.
//
// Every light (rays_per_hit 0, or a room with no more lights than rays_per_hit): one shadow ray
// per light, to a uniform point of a rect light; the estimate is exact but for visibility.
//
// Sampled: rays_per_hit rays, each to a light drawn with probability p_i proportional to an
// estimate w_i, weighted 1 / (rays_per_hit p_i): unbiased whenever w_i > 0 for every light that
// can light the point, so the image converges to the every-light image (tests/render/
// light_sampler_test.cc). The estimate:
// - a room with at most kLightsEstimatedPerHit lights: per hit, the light's unshadowed
//   contribution at its centre (power, distance, the cosines at both ends; a rect light's cosines
//   and distance bounded away from 0 so that a light partly in front of the surface keeps w > 0,
//   and 0 only where it cannot light the point: behind its plane, or wholly behind the surface's);
//   a cost of about 20 flops per light, bounded by the constant (256 lights: about the cost of
//   one shadow ray), which covers Tower's rooms (its corridors see up to 163 lights): drawn from
//   a per-room estimate instead, a corridor's nearby lights were drawn as often as its far ones,
//   and one sample per pixel showed their speckle;
// - more lights: per cell of the room's box, once, power over the squared distance from the
//   light to the cell (at least kNearDistance), 0 for a rect light the whole cell lies behind;
//   cells of at least kCellSize metres, at most kMaxCells, and at most kMaxEstimates estimates
//   in all (32 MiB), so near lights weigh more than far ones along a corridor; a draw is a binary
//   search, so a hit costs O(log lights) and rays_per_hit shadow rays, whatever the count.
// Fewer rays per hit trade noise for time: the variance of a draw grows with how far w is from
// the real contribution (shadows, distance within the room), which more camera samples average.
//
// Thread safety: Sample is const and allocates nothing; Reset is not thread-safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "base/mix.h"
#include "render/room_lights.h"
#include "schema/vec.h"

namespace cellar {

inline constexpr uint32_t kDefaultShadowRaysPerHit = 4;
inline constexpr uint32_t kMaxShadowRaysPerHit = 1024;
inline constexpr uint32_t kLightsEstimatedPerHit = 256;
inline constexpr float kNearDistance = 0.5f;  // metres: lights inside a cell weigh as at 0.5 m
inline constexpr float kCellSize = 2.0f;
inline constexpr int kMaxCells = 64;
inline constexpr size_t kMaxEstimates = size_t(4) << 20;

// The random stream of a light's area sample and of a draw: a hash of the hit's key (the camera
// segment's), the light (or the draw), a stream number and the sample. For sample 0 it is the
// renderer's historical HashKey(key, light, 0x1c, 0): the every-light image did not change.
inline uint64_t LightSampleBits(uint64_t key, uint64_t light, uint64_t stream, uint64_t sample) {
  return SplitMix64Next(key ^ SplitMix64Next(light ^ SplitMix64Next(stream ^ SplitMix64Next(sample))));
}
inline constexpr uint64_t kLightPointStream = 0x1c;
inline constexpr uint64_t kLightDrawStream = 0x2d;
inline float LightUnitFloat(uint64_t bits) { return float(bits >> 40) * 0x1p-24f; }  // [0, 1)

class LightSampler {
 public:
  // `lights` placed in the room's frame; [lo, hi] the room's box in that frame.
  void Reset(std::vector<ShadingLight> lights, Vec3f lo, Vec3f hi, uint32_t rays_per_hit);

  const std::vector<ShadingLight>& lights() const { return lights_; }
  bool every_light() const { return every_light_; }
  // The most shadow rays one hit casts: the lights, or rays_per_hit when they are drawn.
  size_t max_rays_per_hit() const { return every_light_ ? lights_.size() : rays_per_hit_; }

  // Calls emit(wi, dist, weight, light) for each shadow ray of a hit at x (unit normal n): wi the
  // unit direction to the light point, dist its distance, weight the radiance it brings if
  // unoccluded (scale * cos_surface * cos_light / dist^2, over rays_per_hit * p_i when sampled),
  // light the ShadingLight it goes to; the caller multiplies by its BRDF and casts the ray.
  template <class Emit>
  void Sample(Vec3f x, Vec3f n, uint64_t key, Emit&& emit) const {
    if (lights_.empty()) return;
    if (every_light_) {
      for (const ShadingLight& l : lights_) Emit1(l, x, n, key, 0, 1.0f, emit);
      return;
    }
    const double* cdf = cdf_.data();
    double total;
    double local[kLightsEstimatedPerHit];
    if (per_hit_) {
      double sum = 0;
      for (size_t i = 0; i < lights_.size(); ++i) {
        sum += double(Estimate(lights_[i], x, n));
        local[i] = sum;
      }
      cdf = local;
      total = sum;
    } else {
      cdf = cdf_.data() + CellOf(x) * lights_.size();
      total = cdf[lights_.size() - 1];
    }
    if (!(total > 0)) return;
    const size_t count = lights_.size();
    for (uint32_t j = 0; j < rays_per_hit_; ++j) {
      const double u = double(LightUnitFloat(LightSampleBits(key, j, kLightDrawStream, 0))) * total;
      size_t i = size_t(std::upper_bound(cdf, cdf + count, u) - cdf);
      if (i >= count) i = count - 1;
      const double w = cdf[i] - (i > 0 ? cdf[i - 1] : 0.0);
      if (!(w > 0)) continue;  // a rounding at the edge of a zero-width bin
      const double p = w / total;
      Emit1(lights_[i], x, n, key, j + 1, float(1.0 / (double(rays_per_hit_) * p)), emit);
    }
  }

  // The per-hit estimate w_i (exposed for the tests).
  static float Estimate(const ShadingLight& l, Vec3f x, Vec3f n);

 private:
  template <class Emit>
  static void Emit1(const ShadingLight& light, Vec3f x, Vec3f n, uint64_t key, uint32_t sample,
                    float factor, Emit& emit) {
    Vec3f p = light.position;
    if (light.rect) {
      const uint64_t u = LightSampleBits(key, light.id, kLightPointStream, sample);
      p += light.edge_u * LightUnitFloat(u) + light.edge_v * LightUnitFloat(SplitMix64Next(u));
    }
    const Vec3f to = p - x;
    const float d2 = Dot(to, to);
    if (!(d2 > 1e-12f)) return;
    const float dist = std::sqrt(d2);
    const Vec3f wi = to / dist;
    const float cos_surface = Dot(n, wi);
    if (!(cos_surface > 0)) return;
    // A goniometric light's "cosine" is its intensity toward x (scale folds in 1 / its total).
    const float cos_light =
        light.rect ? -Dot(light.normal, wi)
        : light.intensity
            ? light.intensity->Intensity(WorldToLuminaire(-wi, light.edge_u, light.edge_v))
            : 1.0f;
    if (!(cos_light > 0)) return;  // behind a one-sided rectangle, or outside the luminaire's beam
    const Vec3f weight = light.scale * (cos_surface * cos_light / d2 * factor);
    if (!(MaxComponent(weight) > 0)) return;
    emit(wi, dist, weight, light);
  }

  std::vector<ShadingLight> lights_;
  // Room mode: the room's box in cells_[0] x cells_[1] x cells_[2] cells, and for each cell the
  // running sums of its estimates, lights_.size() per cell.
  size_t CellOf(Vec3f x) const {
    size_t c = 0;
    for (int a = 2; a >= 0; --a) {
      const float f = (x[a] - lo_[a]) * inv_cell_[a];
      const int i = f > 0 ? std::min(int(f), cells_[a] - 1) : 0;
      c = c * size_t(cells_[a]) + size_t(i);
    }
    return c;
  }
  std::vector<double> cdf_;
  Vec3f lo_, inv_cell_;
  int cells_[3] = {1, 1, 1};
  uint32_t rays_per_hit_ = 0;
  bool every_light_ = true;
  bool per_hit_ = false;
};

}  // namespace cellar
