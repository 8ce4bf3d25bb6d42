// IntensityTable (schema/intensity_table.h): the cost of a photon's direction drawn from a
// luminaire's table (Sample) and of a shadow ray's intensity (Intensity), against the isotropic
// point light's direction.
//
//   build/bench/bench_intensity_table
#include <benchmark/benchmark.h>

#include <cmath>

#include "schema/intensity_table.h"

namespace cellar {
namespace {

// A downlight's table: 19 vertical angles (0 to 90 by 5), 25 planes (0 to 360 by 15).
std::shared_ptr<const IntensityTable> Downlight() {
  std::vector<float> theta, phi, candela;
  for (int t = 0; t <= 90; t += 5) theta.push_back(float(t));
  for (int p = 0; p <= 360; p += 15) phi.push_back(float(p));
  for (float p : phi) {
    for (float t : theta) {
      const double c = std::cos(t * 3.14159265358979 / 180);
      candela.push_back(float(1000 * c * c * (1 + 0.3 * std::cos(2 * p * 3.14159265358979 / 180))));
    }
  }
  std::shared_ptr<const IntensityTable> out;
  (void)IntensityTable::Make(theta, phi, candela, &out);
  return out;
}

float Unit(uint64_t& s) {
  s = s * 6364136223846793005ull + 1442695040888963407ull;
  return float(s >> 40) * 0x1p-24f;
}

void BM_Sample(benchmark::State& state) {
  auto t = Downlight();
  uint64_t s = 1;
  for (auto _ : state) benchmark::DoNotOptimize(t->Sample(Unit(s), Unit(s), Unit(s)));
}
BENCHMARK(BM_Sample);

void BM_Intensity(benchmark::State& state) {
  auto t = Downlight();
  uint64_t s = 1;
  for (auto _ : state) {
    const float z = -Unit(s), r = std::sqrt(1 - z * z), a = 6.2831853f * Unit(s);
    benchmark::DoNotOptimize(t->Intensity({r * std::cos(a), r * std::sin(a), z}));
  }
}
BENCHMARK(BM_Intensity);

// The point light's draw (UniformSphere's arithmetic), for scale.
void BM_UniformSphere(benchmark::State& state) {
  uint64_t s = 1;
  for (auto _ : state) {
    const float z = 1 - 2 * Unit(s), r = std::sqrt(std::max(0.0f, 1 - z * z)), a = 6.2831853f * Unit(s);
    benchmark::DoNotOptimize(Vec3f{r * std::cos(a), r * std::sin(a), z});
  }
}
BENCHMARK(BM_UniformSphere);

}  // namespace
}  // namespace cellar

BENCHMARK_MAIN();
