// Internal to lib/io: counter-based randomness for the synthetic renderer and writers. Values
// depend only on their inputs (seed, pixel, ...), never on evaluation order, so rendering in
// parallel is deterministic and identical across platforms (no std:: distributions involved).
#pragma once

#include <cmath>
#include <cstdint>

namespace hdc::io::synth::detail {

inline std::uint64_t mix(std::uint64_t x) {  // SplitMix64 finaliser
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

inline std::uint64_t hash(std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0,
                          std::uint64_t d = 0) {
  return mix(mix(mix(mix(a) ^ b) ^ c) ^ d);
}

// Uniform in [0, 1).
inline double uniform(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// Standard normal from two hashes (Box-Muller).
inline double gaussian(std::uint64_t h) {
  const double u1 = 1.0 - uniform(h);
  const double u2 = uniform(mix(h ^ 0x5bd1e995ULL));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// Smooth value noise in [0, 1] over the image plane (cells of `cell` pixels): makes blob-shaped
// holes like a real sensor's rather than salt-and-pepper.
inline double value_noise(std::uint64_t seed, double x, double y, double cell) {
  const double gx = x / cell, gy = y / cell;
  const double fx = std::floor(gx), fy = std::floor(gy);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  auto at = [&](std::int64_t i, std::int64_t j) {
    return uniform(hash(seed, static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(j)));
  };
  const double tx = gx - fx, ty = gy - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  const double top = at(ix, iy) * (1 - sx) + at(ix + 1, iy) * sx;
  const double bottom = at(ix, iy + 1) * (1 - sx) + at(ix + 1, iy + 1) * sx;
  return top * (1 - sy) + bottom * sy;
}

// A small sequential generator for scene layout (few draws, order fixed by the code).
class Sequence {
 public:
  explicit Sequence(std::uint64_t seed) : state_(mix(seed)) {}
  double uniform01() { return uniform(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  int integer(int lo, int hi) {  // inclusive
    return lo + static_cast<int>(uniform01() * (hi - lo + 1));
  }
  std::uint64_t next() { return state_ = mix(state_); }

 private:
  static double uniform(std::uint64_t h) { return detail::uniform(h); }
  std::uint64_t state_;
};

}  // namespace hdc::io::synth::detail
