// A small deterministic random generator whose streams are identical on every
// platform and standard library (std::*_distribution is not), so that the same
// seed gives byte-identical stores, captures and sensor noise everywhere.
//
//   Rng rng(seed);
//   Rng layout = rng.Fork("layout");   // independent stream per purpose
//   double w = layout.Uniform(1.0, 1.8);
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

namespace gist {

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed ^ 0x9E3779B97F4A7C15ull) { Next(); }

  // splitmix64: passes BigCrush, one 64-bit add and three multiplies per draw.
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  // A generator for a named sub-purpose; independent of draws made on this one.
  Rng Fork(std::string_view purpose) const {
    uint64_t h =
        0xcbf29ce484222325ull;  // FNV-1a of the purpose, mixed with the state
    for (char c : purpose) h = (h ^ static_cast<uint8_t>(c)) * 0x100000001b3ull;
    return Rng(state_ ^ h);
  }
  Rng Fork(uint64_t index) const {
    return Rng(state_ ^ (index * 0xD6E8FEB86659FD93ull + 1));
  }

  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive). Requires lo <= hi.
  int64_t UniformInt(int64_t lo, int64_t hi) {
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
    return lo + static_cast<int64_t>(span == 0 ? Next() : Next() % span);
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal by Box–Muller (one value per call; deterministic).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double Normal(double mean, double sd) { return mean + sd * Normal(); }

  // Index drawn with probability proportional to weights (all >= 0, sum > 0).
  size_t Weighted(const std::vector<double>& weights) {
    double total = 0;
    for (double w : weights) total += w;
    double r = Uniform() * total;
    for (size_t i = 0; i < weights.size(); ++i) {
      if (r < weights[i]) return i;
      r -= weights[i];
    }
    return weights.empty() ? 0 : weights.size() - 1;
  }

  // Fisher–Yates, deterministic.
  template <typename T>
  void Shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) {
      std::swap(
          v[i - 1],
          v[static_cast<size_t>(UniformInt(0, static_cast<int64_t>(i) - 1))]);
    }
  }

 private:
  uint64_t state_;
};

}  // namespace gist
