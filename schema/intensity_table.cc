#include "schema/intensity_table.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "base/math.h"

namespace cellar {
namespace {

constexpr double kDeg = kPi / 180.0;

}  // namespace

Vec3f BlackBodyRgb(double kelvin) {
  const double t = std::clamp(kelvin, kMinCct, kMaxCct);
  const double t1 = 1e3 / t, t2 = t1 * t1, t3 = t2 * t1;  // in thousands of kelvin, inverted
  const double x = t <= 4000 ? -0.2661239 * t3 - 0.2343589 * t2 + 0.8776956 * t1 + 0.179910
                             : -3.0258469 * t3 + 2.1070379 * t2 + 0.2226347 * t1 + 0.240390;
  const double x2 = x * x, x3 = x2 * x;
  double y;
  if (t <= 2222) {
    y = -1.1063814 * x3 - 1.34811020 * x2 + 2.18555832 * x - 0.20219683;
  } else if (t <= 4000) {
    y = -0.9549476 * x3 - 1.37418593 * x2 + 2.09137015 * x - 0.16748867;
  } else {
    y = 3.0817580 * x3 - 5.87338670 * x2 + 3.75112997 * x - 0.37001483;
  }
  const double X = x / y, Y = 1.0, Z = (1 - x - y) / y;
  double rgb[3] = {3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z,
                   -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z,
                   0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z};
  double lum = 0;
  for (int c = 0; c < 3; ++c) {
    rgb[c] = std::max(rgb[c], 0.0);
    lum += kLuminanceWeights[c] * rgb[c];
  }
  return {float(rgb[0] / lum), float(rgb[1] / lum), float(rgb[2] / lum)};
}

double CorrelatedColourTemperature(Vec3f rgb) {
  const double r = rgb.x, g = rgb.y, b = rgb.z;
  const double X = 0.4124564 * r + 0.3575761 * g + 0.1804375 * b;
  const double Y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  const double Z = 0.0193339 * r + 0.1191920 * g + 0.9503041 * b;
  const double sum = X + Y + Z;
  if (!(sum > 0)) return 0;
  const double x = X / sum, y = Y / sum;
  const double n = (x - 0.3320) / (0.1858 - y);
  return 449 * n * n * n + 3525 * n * n + 6823.3 * n + 5520.33;
}

Status IntensityTable::Make(std::vector<float> theta_deg, std::vector<float> phi_deg,
                            std::vector<float> candela, std::shared_ptr<const IntensityTable>* out) {
  const size_t nt = theta_deg.size(), np = phi_deg.size();
  if (nt < 2 || np < 2 || nt > kMaxAngles || np > kMaxAngles) {
    return Status::InvalidArgument("intensity table: " + std::to_string(nt) + " vertical and " +
                                   std::to_string(np) +
                                   " horizontal angles (2 to 4096 of each needed)");
  }
  if (candela.size() != nt * np) {
    return Status::InvalidArgument("intensity table: " + std::to_string(candela.size()) +
                                   " values for " + std::to_string(nt) + " x " +
                                   std::to_string(np) + " angles");
  }
  for (size_t i = 0; i < nt; ++i) {
    if (!(theta_deg[i] >= 0 && theta_deg[i] <= 180) || (i > 0 && !(theta_deg[i] > theta_deg[i - 1]))) {
      return Status::InvalidArgument(
          "intensity table: vertical angles must ascend strictly within [0, 180]");
    }
  }
  for (size_t i = 0; i < np; ++i) {
    if (!(phi_deg[i] >= 0 && phi_deg[i] <= 360) || (i > 0 && !(phi_deg[i] > phi_deg[i - 1]))) {
      return Status::InvalidArgument(
          "intensity table: horizontal angles must ascend strictly within [0, 360]");
    }
  }
  if (phi_deg.front() != 0 || phi_deg.back() != 360) {
    return Status::InvalidArgument("intensity table: horizontal angles must run from 0 to 360");
  }
  for (float c : candela) {
    if (!(std::isfinite(c) && c >= 0)) {
      return Status::InvalidArgument("intensity table: a value is not finite and >= 0");
    }
  }
  for (size_t t = 0; t < nt; ++t) {
    if (candela[t] != candela[(np - 1) * nt + t]) {
      return Status::InvalidArgument(
          "intensity table: the planes at 0 and 360 degrees differ");
    }
  }
  std::shared_ptr<IntensityTable> table(new IntensityTable());
  table->theta_ = std::move(theta_deg);
  table->phi_ = std::move(phi_deg);
  table->candela_ = std::move(candela);
  const IntensityTable& T = *table;
  table->mu_.resize(nt);
  for (size_t t = 0; t < nt; ++t) {
    const float th = T.theta_[t];
    table->mu_[t] = th == 90 ? 0.0 : th == 180 ? -1.0 : std::cos(th * kDeg);
  }
  table->cdf_.resize((nt - 1) * (np - 1) * 4);
  double sum = 0;
  for (size_t p = 0; p + 1 < np; ++p) {
    const double dphi = (T.phi_[p + 1] - T.phi_[p]) * kDeg;
    for (size_t t = 0; t + 1 < nt; ++t) {
      const double quarter = 0.25 * dphi * (T.mu_[t] - T.mu_[t + 1]);
      const float* c0 = &T.candela_[p * nt];
      const float* c1 = &T.candela_[(p + 1) * nt];
      // Terms: bit 0 the phi corner (p, p + 1), bit 1 the theta corner (t, t + 1).
      const double terms[4] = {c0[t] * quarter, c1[t] * quarter, c0[t + 1] * quarter,
                               c1[t + 1] * quarter};
      double* cdf = &table->cdf_[(p * (nt - 1) + t) * 4];
      for (int k = 0; k < 4; ++k) cdf[k] = sum += terms[k];
    }
  }
  table->total_ = sum;
  table->max_ = *std::max_element(T.candela_.begin(), T.candela_.end());
  if (!(sum > 0)) return Status::InvalidArgument("intensity table: every value is 0");
  *out = std::move(table);
  return Status::OK();
}

namespace {

// The bilinear value in cell (t, p) of a table of nt vertical angles, at fractions ft (towards
// t + 1) and fp (towards p + 1).
double Bilinear(const float* candela, size_t nt, size_t t, size_t p, double ft, double fp) {
  const float* c0 = &candela[p * nt];
  const float* c1 = &candela[(p + 1) * nt];
  return (1 - fp) * ((1 - ft) * c0[t] + ft * c0[t + 1]) + fp * ((1 - ft) * c1[t] + ft * c1[t + 1]);
}

}  // namespace

float IntensityTable::IntensityAt(double theta, double phi) const {
  if (!(theta >= theta_.front() && theta <= theta_.back())) return 0;
  const size_t nt = theta_.size();
  size_t t = size_t(std::upper_bound(theta_.begin(), theta_.end(), float(theta)) - theta_.begin());
  t = std::clamp<size_t>(t, 1, nt - 1) - 1;
  const double mu = theta == 90 ? 0.0 : theta == 180 ? -1.0 : std::cos(theta * kDeg);
  return Lookup(t, (mu_[t] - mu) / (mu_[t] - mu_[t + 1]), phi);
}

float IntensityTable::Intensity(Vec3f local) const {
  const double mu = std::clamp(double(local.z), -1.0, 1.0);
  if (!(mu <= mu_.front() && mu >= mu_.back())) return 0;
  // The cell: mu_ descends.
  size_t t = size_t(std::upper_bound(mu_.begin(), mu_.end(), mu, std::greater<double>()) -
                    mu_.begin());
  t = std::clamp<size_t>(t, 1, mu_.size() - 1) - 1;
  double phi = std::atan2(double(local.y), double(local.x)) / kDeg;
  if (phi < 0) phi += 360;
  return Lookup(t, (mu_[t] - mu) / (mu_[t] - mu_[t + 1]), phi);
}

float IntensityTable::Lookup(size_t t, double ft, double phi) const {
  const size_t np = phi_.size();
  phi = std::clamp(phi, 0.0, 360.0);
  size_t p = size_t(std::upper_bound(phi_.begin(), phi_.end(), float(phi)) - phi_.begin());
  p = std::clamp<size_t>(p, 1, np - 1) - 1;
  const double fp = (phi - phi_[p]) / double(phi_[p + 1] - phi_[p]);
  ft = std::clamp(ft, 0.0, 1.0);
  return float(std::max(Bilinear(candela_.data(), theta_.size(), t, p, ft, fp), 0.0));
}

Vec3f IntensityTable::Sample(float u1, float u2, float u3) const {
  const size_t nt = theta_.size();
  const double pick = double(u1) * total_;
  size_t i = size_t(std::upper_bound(cdf_.begin(), cdf_.end(), pick) - cdf_.begin());
  if (i >= cdf_.size()) i = cdf_.size() - 1;
  while (i > 0 && cdf_[i] == (i > 0 ? cdf_[i - 1] : 0.0)) --i;  // never a zero-weight term
  const size_t cell = i / 4, corner = i % 4;
  const size_t p = cell / (nt - 1), t = cell % (nt - 1);
  // phi: density proportional to its linear weight over the cell.
  const double pa = phi_[p], pb = phi_[p + 1];
  const double s = std::sqrt(double(u2));
  const double phi = (corner & 1) ? pa + (pb - pa) * s : pb - (pb - pa) * s;
  // cos theta: density proportional to its linear weight over the cell (1 at its corner).
  const double ma = mu_[t], mb = mu_[t + 1], r = std::sqrt(double(u3));
  const double mu = (corner & 2) ? ma - (ma - mb) * r : mb + (ma - mb) * r;
  const double st = std::sqrt(std::max(0.0, 1 - mu * mu)), ph = phi * kDeg;
  return {float(st * std::cos(ph)), float(st * std::sin(ph)), float(mu)};
}

}  // namespace cellar
