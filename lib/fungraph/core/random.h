#pragma once
// Portable seeded randomness. std::normal_distribution and friends differ between standard
// libraries, so fungraph draws from its own SplitMix64 stream: the same seed gives the same numbers
// everywhere. Parallel code derives one stream per item (`Rng(seed, item_idx)`) so results do not
// depend on thread scheduling.

#include <cmath>
#include <cstdint>

namespace fungraph {

class Rng {
 public:
  explicit Rng(uint64_t seed, uint64_t stream = 0)
      : state_(Mix(seed ^ Mix(stream + 0x9E3779B97F4A7C15ull))) {}

  uint64_t NextU64() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    return Mix(z);
  }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n); n > 0.
  uint64_t Index(uint64_t n) { return NextU64() % n; }
  int Int(int lo, int hi_inclusive) {
    return lo + static_cast<int>(Index(static_cast<uint64_t>(hi_inclusive - lo + 1)));
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal by Box-Muller (one value per call; no cached state).
  double Normal() {
    double u1 = Uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }

 private:
  static uint64_t Mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  uint64_t state_;
};

}  // namespace fungraph
