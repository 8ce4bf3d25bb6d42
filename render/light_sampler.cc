#include "render/light_sampler.h"

#include <utility>

#include "base/math.h"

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
    if (!(c > 0)) return 0;
    const float d = std::sqrt(d2);
    // Goniometric: its exact intensity toward x (0 outside its beam, where it cannot light x).
    const float i =
        l.intensity ? l.intensity->Intensity(WorldToLuminaire(to * (-1.0f / d), l.edge_u, l.edge_v))
                    : 1.0f;
    return Sum(l.scale) * i * c / (d2 * d);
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
  // Cells along each axis: of at least kCellSize, the longest axes cut first, within the bounds.
  const size_t max_cells =
      std::max<size_t>(1, std::min<size_t>(kMaxCells, kMaxEstimates / lights_.size()));
  for (int a = 0; a < 3; ++a) cells_[a] = 1;
  for (;;) {
    int best = -1;
    float longest = 0;
    for (int a = 0; a < 3; ++a) {
      const float size = (hi[a] - lo[a]) / float(cells_[a] + 1);
      if (size >= kCellSize && size > longest) longest = size, best = a;
    }
    const size_t count = size_t(cells_[0]) * size_t(cells_[1]) * size_t(cells_[2]);
    if (best < 0 || count / size_t(cells_[best]) * size_t(cells_[best] + 1) > max_cells) break;
    ++cells_[best];
  }
  lo_ = lo;
  for (int a = 0; a < 3; ++a) {
    const float size = (hi[a] - lo[a]) / float(cells_[a]);
    inv_cell_[a] = size > 0 ? 1.0f / size : 0.0f;
  }
  const size_t count = size_t(cells_[0]) * size_t(cells_[1]) * size_t(cells_[2]);
  cdf_.resize(count * lights_.size());
  for (size_t c = 0; c < count; ++c) {
    // The cell's box: c = (k * cells_[1] + j) * cells_[0] + i.
    const int idx[3] = {int(c % size_t(cells_[0])), int(c / size_t(cells_[0]) % size_t(cells_[1])),
                        int(c / size_t(cells_[0]) / size_t(cells_[1]))};
    Vec3f clo, chi;
    for (int a = 0; a < 3; ++a) {
      const float size = (hi[a] - lo[a]) / float(cells_[a]);
      clo[a] = lo[a] + size * float(idx[a]);
      chi[a] = idx[a] + 1 == cells_[a] ? hi[a] : lo[a] + size * float(idx[a] + 1);
    }
    double sum = 0;
    for (size_t li = 0; li < lights_.size(); ++li) {
      const ShadingLight& l = lights_[li];
      Vec3f at = l.position;
      bool any_in_front = true;
      if (l.rect) {
        at = l.position + (l.edge_u + l.edge_v) * 0.5f;
        any_in_front = false;
        for (int k = 0; k < 8; ++k) {
          const Vec3f corner{(k & 1) ? chi.x : clo.x, (k & 2) ? chi.y : clo.y,
                             (k & 4) ? chi.z : clo.z};
          any_in_front |= Dot(l.normal, corner - l.position) > 0;
        }
      }
      // Squared distance from the light to the cell.
      float d2 = 0;
      for (int a = 0; a < 3; ++a) {
        const float e = std::max({clo[a] - at[a], 0.0f, at[a] - chi[a]});
        d2 += e * e;
      }
      d2 = std::max(d2, kNearDistance * kNearDistance);
      // A goniometric light weighs as its mean intensity (its total / 4 pi), > 0 everywhere: its
      // beam is not checked against the cell, so that w > 0 wherever it can light.
      const float mean = l.intensity ? float(l.intensity->total()) / (4 * kPiF) : 1.0f;
      const float w = any_in_front ? Sum(l.scale) * mean / d2 : 0.0f;
      sum += double(std::max(w, 0.0f));
      cdf_[c * lights_.size() + li] = sum;
    }
  }
}

}  // namespace cellar
