// A luminaire's luminous intensity distribution (type C photometry, as IES LM-63 files give it)
// and the photometric conventions that turn lumens into the tracer's RGB watts.
//
// Angles: theta (vertical) from the luminaire's aim (theta 0) to its back (180); phi (horizontal,
// the C plane) from its C0 axis, counter-clockwise seen from behind the luminaire looking along
// its aim: with the aim straight down (0, 0, -1) and C0 along +x, C90 is +y. In the luminaire's
// frame a direction is (sin t cos p, sin t sin p, cos t) on the axes (C0, Cross(C0, aim), aim).
//
// The table is the full circle of C planes, phi from 0 to 360 inclusive (a parser expands the
// symmetric variants of a file); theta covers [theta_first, theta_last] within [0, 180] and the
// intensity is 0 outside it. Between the tabulated angles the intensity is bilinear in
// (cos theta, phi): exact at the table's angles like any interpolation of it, exact for a cosine
// (Lambertian) distribution, and with it a cell's flux and a draw are closed-form. The total
// flux, the sampling and the evaluation all use that one function, so the photons a tracer emits
// by Sample and the direct light computed by Intensity agree exactly.
//
// Sampling: a direction is drawn with density I / total per steradian, exactly: over a cell
// (d omega = d cos theta d phi) the bilinear intensity is a sum of four terms, a corner's value
// times a linear weight in cos theta times one in phi, each of integral value * d(cos) d(phi) / 4;
// a draw picks one (cell, corner) term from a table of running sums (binary search), then
// cos theta and phi each by inverting its linear weight (a square root). Three uniforms, no
// allocation, no iteration.
//
// Thread safety: immutable once made; shared by every copy of the Light that holds it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/vec.h"

namespace cellar {

// Lumens per watt of the tracer's RGB power: lm = kLumensPerWatt * (0.2126 R + 0.7152 G +
// 0.0722 B), the same convention as the illuminance the probe reports (render/irradiance.h): 683
// lm/W is the photopic maximum (555 nm) and the weights are Rec. 709 luminance, which sum to 1.
// So a luminaire of F lumens has RGB power (F / 683) * rgb, rgb its colour with luminance 1.
inline constexpr double kLumensPerWatt = 683.0;
inline constexpr double kLuminanceWeights[3] = {0.2126, 0.7152, 0.0722};

inline double LuminousFlux(Vec3f watts) {  // lumens
  return kLumensPerWatt * (kLuminanceWeights[0] * watts.x + kLuminanceWeights[1] * watts.y +
                           kLuminanceWeights[2] * watts.z);
}

// Colour temperatures accepted: those of the Planckian locus approximation used.
inline constexpr double kMinCct = 1667, kMaxCct = 25000;  // kelvin

// The linear Rec. 709 RGB of a black body at `kelvin` (clamped to [kMinCct, kMaxCct]), scaled to
// luminance 1: its chromaticity from Kim et al.'s cubic fit of the Planckian locus (CIE 1931 xy),
// then XYZ (Y = 1) to linear sRGB; a negative channel (below about 1,900 K) is clamped to 0 and
// the result scaled to luminance 1 again. 6,504 K is about (1, 1, 1).
Vec3f BlackBodyRgb(double kelvin);

// The correlated colour temperature of an RGB colour (McCamy's formula on its CIE 1931 xy); 0 for
// black. Equal channels give about 6,504 K (D65, the white of Rec. 709).
double CorrelatedColourTemperature(Vec3f rgb);

class IntensityTable {
 public:
  // Limits a stored table is checked against (a real file has a few hundred values).
  static constexpr uint32_t kMaxAngles = 4096;
  static constexpr uint64_t kMaxValues = uint64_t(1) << 22;

  // theta_deg: at least 2, strictly ascending, within [0, 180]; phi_deg: at least 2, strictly
  // ascending from 0 to 360 (the full circle); candela: theta_deg.size() * phi_deg.size() finite
  // values >= 0, candela[p * theta count + t] at (theta_deg[t], phi_deg[p]), not all 0; the values
  // at phi 0 and phi 360 must be equal (one plane). InvalidArgument naming the first problem.
  static Status Make(std::vector<float> theta_deg, std::vector<float> phi_deg,
                     std::vector<float> candela, std::shared_ptr<const IntensityTable>* out);

  const std::vector<float>& theta_deg() const { return theta_; }
  const std::vector<float>& phi_deg() const { return phi_; }
  const std::vector<float>& candela() const { return candela_; }

  // The integral of the intensity over the sphere: lumens for a table in candela.
  double total() const { return total_; }
  // The largest tabulated value.
  float max_intensity() const { return max_; }

  // The intensity toward unit direction `local` of the luminaire's frame (x C0, y C90, z aim).
  float Intensity(Vec3f local) const;
  // The intensity at (theta, phi) in degrees; phi in [0, 360].
  float IntensityAt(double theta_deg, double phi_deg) const;
  // A unit direction of the luminaire's frame drawn with density Intensity / total, from three
  // uniforms in [0, 1).
  Vec3f Sample(float u1, float u2, float u3) const;

  bool operator==(const IntensityTable& o) const {
    return theta_ == o.theta_ && phi_ == o.phi_ && candela_ == o.candela_;
  }

 private:
  IntensityTable() = default;
  // The value in vertical cell t at fraction ft of its cos theta span (towards t + 1), phi degrees.
  float Lookup(size_t t, double ft, double phi) const;
  std::vector<float> theta_, phi_, candela_;
  std::vector<double> mu_;  // cos(theta_), descending (exactly 0 at 90 and -1 at 180 degrees)
  // Running sums of the (cell, corner) terms: 4 per cell, cell c = p * (theta count - 1) + t.
  std::vector<double> cdf_;
  double total_ = 0;
  float max_ = 0;
};

// A luminaire's frame: the world (room-local) direction of local direction `local`; `c0` and
// `aim` unit and perpendicular.
inline Vec3f LuminaireToWorld(Vec3f local, Vec3f c0, Vec3f aim) {
  return c0 * local.x + Cross(c0, aim) * local.y + aim * local.z;
}
inline Vec3f WorldToLuminaire(Vec3f world, Vec3f c0, Vec3f aim) {
  return {Dot(world, c0), Dot(world, Cross(c0, aim)), Dot(world, aim)};
}

}  // namespace cellar
