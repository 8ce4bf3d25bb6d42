// Irradiance at a surface point from a room's photon map: the density estimate a lighting designer
// asks for (`cellar probe`), with the direct part (photons straight from a light, bounce 0) and
// the indirect part (bounce >= 1) reported apart.
//
// The estimate gathers the (at most k) nearest photons within max_radius of the point whose stored
// normal faces the query normal (PhotonMap::FindNearest), and weights each photon's power by a
// radially symmetric kernel normalised over the disc of radius r (r: the distance of the farthest
// photon found, or max_radius when fewer than k lie within it):
//
//   constant      w = 1 / (pi r^2)                     the paper's (and Jensen's) estimate
//   cone          w = 3 (1 - d/r) / (pi r^2)           Jensen's cone filter with k = 1, whose
//                                                      normalisation 1 - 2/(3k) is 1/3
//   epanechnikov  w = 2 (1 - d^2/r^2) / (pi r^2)       the 2D Epanechnikov kernel (integral 1)
//
// E = sum over photons of power * w, in W/m^2 per RGB channel. Bias, for photons of density
// lambda (per m^2) on a plane:
//   - r = max_radius (fewer than k found): the count is Poisson, every kernel is unbiased for a
//     uniform or linearly varying density (the linear term is odd over the disc), and the relative
//     standard deviation of the constant kernel is 1/sqrt(n) for n photons expected in the disc;
//   - r set by the k-th photon: pi r^2 lambda is Gamma(k, 1). The constant kernel counts the k-th
//     photon, on the boundary, with full weight: E[estimate] = lambda k / (k - 1), relative
//     standard deviation 1 / sqrt(k - 2). The cone and Epanechnikov kernels give the k-th photon
//     weight 0, and the k - 1 inside are uniform in the disc given r: unbiased.
//   - a curved density lambda(x) = lambda0 + x^T H x / 2 adds r^2 tr(H) / 8 (constant kernel).
// On a sphere, chord distance makes the cap within distance r exactly pi r^2 in area (Archimedes),
// so a uniform density on a sphere has no curvature bias either.
//
// Thread safety: an IrradianceEstimator holds a scratch buffer; use one per thread. The PhotonMap
// may be shared.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "render/photon_map.h"
#include "schema/vec.h"

namespace cellar {

enum class IrradianceFilter : uint8_t { kConstant, kCone, kEpanechnikov };

const char* IrradianceFilterName(IrradianceFilter filter);  // "constant", "cone", "epanechnikov"
// InvalidArgument "--filter takes constant, cone or epanechnikov, not 'x'" otherwise.
Status ParseIrradianceFilter(const std::string& name, IrradianceFilter* filter);

// The kernel weight (1/m^2) of a photon at squared distance d2 from the query, for a disc of
// squared radius r2 > 0 (see the table above). Zero outside the disc.
float IrradianceKernel(IrradianceFilter filter, float d2, float r2);

// The caustic map's sample-point estimate (render/portal_gather.h, CausticIrradiance): the
// defaults of the renderer and of the probe, one place so that the two agree. m: the neighbour
// whose distance is a caustic photon's bandwidth; the bandwidth's bound (metres).
inline constexpr uint32_t kDefaultCausticNeighbours = 40;
inline constexpr float kDefaultCausticMaxRadius = 0.3f;

struct IrradianceOptions {
  uint32_t k = 100;         // photons per estimate, at most
  float max_radius = 0.5f;  // metres
  IrradianceFilter filter = IrradianceFilter::kConstant;
  // Photons whose stored normal makes a cosine below this with the query normal are left out
  // (they lie on a surface facing elsewhere); <= -1 keeps every photon. See PhotonQuery.
  float min_normal_cos = 0.5f;
};

// InvalidArgument naming the option when k is 0 or above kMaxIrradianceK, or max_radius is not a
// positive finite number.
Status CheckIrradianceOptions(const IrradianceOptions& options);
inline constexpr uint32_t kMaxIrradianceK = 100000;

struct Irradiance {
  Vec3f direct;                 // W/m^2 per channel: photons straight from a light (bounce 0)
  Vec3f indirect;               // reflected at least once (bounce >= 1)
  Vec3f total;                  // direct + indirect
  uint32_t photons = 0;         // photons in the estimate
  uint32_t direct_photons = 0;  // of which bounce 0
  float radius = 0;             // metres: the disc's radius (max_radius when fewer than k found)
};

// Photometry. The luminous weights are Rec. 709 / sRGB luminance (Y = 0.2126 R + 0.7152 G +
// 0.0722 B); they sum to 1, so for white light (equal channels E) the illuminance is 683 * E lux.
inline constexpr float kLuminousEfficacy = 683.0f;  // lm/W
inline constexpr Vec3f kLuminousWeights{0.2126f, 0.7152f, 0.0722f};
// Adds photon p's power times `weight` (its kernel weight) to e's direct part (bounce 0, straight
// from a light) or indirect part. Every estimate sums its photons through this.
inline void AddPhotonPower(const PhotonNode& p, float weight, Irradiance* e) {
  const Vec3f power = DecodeRgbe(p.power) * weight;
  if (p.bounce() == 0) {
    e->direct += power;
    ++e->direct_photons;
  } else {
    e->indirect += power;
  }
}

inline float Illuminance(Vec3f irradiance) {  // lux
  return kLuminousEfficacy * Dot(kLuminousWeights, irradiance);
}

class IrradianceEstimator {
 public:
  // REQUIRES: CheckIrradianceOptions(options).ok(). Allocates the scratch of k photons here, once.
  explicit IrradianceEstimator(const IrradianceOptions& options);

  // The estimate at `position` (room-local, the map's frame) on a surface of unit `normal`
  // (pointing to the side the light arrives from, as the stored photon normals do). An empty
  // neighbourhood gives zeros and radius = max_radius. When every photon found lies exactly at
  // the query point (r = 0) the density is undefined: zeros, radius 0, `photons` still counted.
  // No allocation.
  Irradiance Estimate(const PhotonMap& map, Vec3f position, Vec3f normal);

  const IrradianceOptions& options() const { return options_; }

 private:
  IrradianceOptions options_;
  std::vector<FoundPhoton> found_;
};

}  // namespace cellar
