#include "assets/synth_texture.h"

#include <algorithm>
#include <cmath>

namespace twinlabel {
namespace {

// A fixed permutation of 0..255 (doubled to avoid wrapping), the lattice hash of classic Perlin noise. Seeds
// shift the lattice instead of changing the table, so one table serves every seed.
struct Permutation {
  uint8_t p[512] = {};
  constexpr Permutation() {
    uint8_t base[256] = {};
    for (int i = 0; i < 256; ++i) base[i] = static_cast<uint8_t>(i);
    uint32_t state = 0x2545F491u;
    for (int i = 255; i > 0; --i) {
      state = state * 1664525u + 1013904223u;
      const int j = static_cast<int>((state >> 8) % static_cast<uint32_t>(i + 1));
      const uint8_t t = base[i];
      base[i] = base[j];
      base[j] = t;
    }
    for (int i = 0; i < 512; ++i) p[i] = base[i & 255];
  }
};

constexpr Permutation kPermutation{};

inline const uint8_t* Perm() { return kPermutation.p; }

// Lattice offsets of a seed (large, so different seeds use unrelated parts of the lattice).
inline void SeedOffset(uint32_t seed, int32_t* ox, int32_t* oy, int32_t* oz) {
  uint32_t h = seed * 0x9E3779B9u + 0x7F4A7C15u;
  h ^= h >> 16;
  h *= 0x85EBCA6Bu;
  h ^= h >> 13;
  *ox = static_cast<int32_t>(h & 0xFFu) + 17;
  *oy = static_cast<int32_t>((h >> 8) & 0xFFu) + 59;
  *oz = static_cast<int32_t>((h >> 16) & 0xFFu) + 101;
}

// Hash of a lattice cell whose seed offsets were already added: three 8-bit values (feature point offsets).
inline uint32_t HashCell(int32_t x, int32_t y, int32_t z) {
  const uint8_t* P = Perm();
  const uint32_t a = P[P[P[x & 255] + (y & 255)] + (z & 255)];
  const uint32_t b = P[a + 101];
  const uint32_t c = P[b + 57];
  return a | (b << 8) | (c << 16);
}

// floor() for the noise lattice without a libm call (the build targets baseline x86-64, without SSE4.1 roundss).
inline int32_t FastFloor(float x) {
  const int32_t i = static_cast<int32_t>(x);
  return x < static_cast<float>(i) ? i - 1 : i;
}

inline float Fade(float t) { return t * t * t * (t * (t * 6.f - 15.f) + 10.f); }

// The 12 cube-edge directions of improved Perlin noise (4 repeated to fill 16).
constexpr float kGrad[16][3] = {{1, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {-1, -1, 0}, {1, 0, 1},  {-1, 0, 1},
                                {1, 0, -1}, {-1, 0, -1}, {0, 1, 1}, {0, -1, 1}, {0, 1, -1}, {0, -1, -1},
                                {1, 1, 0}, {0, -1, 1}, {-1, 1, 0}, {0, -1, -1}};

inline float Grad(uint32_t h, float x, float y, float z) {
  const float* g = kGrad[h & 15u];
  return g[0] * x + g[1] * y + g[2] * z;
}

inline float Lerp(float a, float b, float t) { return a + t * (b - a); }

inline float SmoothStep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.f, 1.f);
  return t * t * (3.f - 2.f * t);
}

inline Eigen::Vector3f Mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) { return a + t * (b - a); }

// 1 on the zero set of the noise, falling to 0 away from it: thin, branching, vessel-like lines on a surface.
inline float Ridge(const Eigen::Vector3f& p, uint32_t seed, float sharpness) {
  const float r = 1.f - std::abs(GradientNoise(p, seed));
  return SmoothStep(1.f - sharpness, 1.f - 0.25f * sharpness, r);
}

}  // namespace

float GradientNoise(const Eigen::Vector3f& p, uint32_t seed) {
  const int32_t ix = FastFloor(p.x()), iy = FastFloor(p.y()), iz = FastFloor(p.z());
  int32_t ox, oy, oz;
  SeedOffset(seed, &ox, &oy, &oz);
  const int X = (ix + ox) & 255, Y = (iy + oy) & 255, Z = (iz + oz) & 255;
  const float x = p.x() - static_cast<float>(ix), y = p.y() - static_cast<float>(iy), z = p.z() - static_cast<float>(iz);
  const float u = Fade(x), v = Fade(y), w = Fade(z);
  const uint8_t* P = Perm();
  const int A = P[X] + Y, AA = P[A] + Z, AB = P[A + 1] + Z;
  const int B = P[X + 1] + Y, BA = P[B] + Z, BB = P[B + 1] + Z;
  const float n000 = Grad(P[AA], x, y, z), n100 = Grad(P[BA], x - 1, y, z);
  const float n010 = Grad(P[AB], x, y - 1, z), n110 = Grad(P[BB], x - 1, y - 1, z);
  const float n001 = Grad(P[AA + 1], x, y, z - 1), n101 = Grad(P[BA + 1], x - 1, y, z - 1);
  const float n011 = Grad(P[AB + 1], x, y - 1, z - 1), n111 = Grad(P[BB + 1], x - 1, y - 1, z - 1);
  return Lerp(Lerp(Lerp(n000, n100, u), Lerp(n010, n110, u), v), Lerp(Lerp(n001, n101, u), Lerp(n011, n111, u), v),
              w);
}

float FractalNoise(const Eigen::Vector3f& p, int octaves, uint32_t seed) {
  float sum = 0.f, amplitude = 1.f, norm = 0.f;
  Eigen::Vector3f q = p;
  for (int i = 0; i < octaves; ++i) {
    sum += amplitude * GradientNoise(q, seed + 977u * static_cast<uint32_t>(i));
    norm += amplitude;
    amplitude *= 0.5f;
    // Double the frequency and shift, so octaves do not share lattice points.
    q = 2.f * q + Eigen::Vector3f(17.13f, -5.71f, 3.37f);
  }
  return sum / norm * 1.4f;
}

CellularSample CellularNoise(const Eigen::Vector3f& p, uint32_t seed) {
  // Feature points stay in the middle 70% of their cells, so the 2 x 2 x 2 cells nearest to p (instead of all
  // 27 neighbours) almost always hold the nearest and second-nearest points.
  const int32_t ix = FastFloor(p.x()), iy = FastFloor(p.y()), iz = FastFloor(p.z());
  const float rx = p.x() - static_cast<float>(ix), ry = p.y() - static_cast<float>(iy),
              rz = p.z() - static_cast<float>(iz);
  const int sx = rx < 0.5f ? -1 : 0, sy = ry < 0.5f ? -1 : 0, sz = rz < 0.5f ? -1 : 0;
  int32_t ox0, oy0, oz0;
  SeedOffset(seed, &ox0, &oy0, &oz0);
  float d1 = 1e9f, d2 = 1e9f;
  uint32_t best = 0;
  for (int dz = sz; dz <= sz + 1; ++dz)
    for (int dy = sy; dy <= sy + 1; ++dy)
      for (int dx = sx; dx <= sx + 1; ++dx) {
        const uint32_t h = HashCell(ix + dx + ox0, iy + dy + oy0, iz + dz + oz0);
        constexpr float kScale = 0.7f / 256.f;
        const float ox = 0.15f + kScale * static_cast<float>(h & 255u);
        const float oy = 0.15f + kScale * static_cast<float>((h >> 8) & 255u);
        const float oz = 0.15f + kScale * static_cast<float>((h >> 16) & 255u);
        const float qx = dx + ox - rx, qy = dy + oy - ry, qz = dz + oz - rz;
        const float d = qx * qx + qy * qy + qz * qz;
        if (d < d1) {
          d2 = d1;
          d1 = d;
          best = h;
        } else if (d < d2) {
          d2 = d;
        }
      }
  CellularSample s;
  s.f1 = std::sqrt(d1);
  s.f2 = std::sqrt(d2);
  s.cell_id = static_cast<float>(best & 0xFFFFu) / 65536.f;
  return s;
}

Eigen::Vector4f MaterialLowFrequency(SynthMaterial material, const Eigen::Vector3f& p, uint32_t seed) {
  switch (material) {
    case SynthMaterial::kParenchyma:
      return {GradientNoise(p / 25.f, seed + 1), GradientNoise(p / 25.f, seed + 2),
              0.5f + 0.5f * FractalNoise(p / 9.f, 3, seed + 3),
              FractalNoise(p / 14.f + Eigen::Vector3f(3.1f, 0, 0), 2, seed + 5)};
    case SynthMaterial::kTumour: return {0.5f + 0.5f * FractalNoise(p / 5.f, 3, seed + 12), 0, 0, 0};
    case SynthMaterial::kArtery: return {0.5f + 0.5f * FractalNoise(p / 4.f, 3, seed + 21), 0, 0, 0};
    case SynthMaterial::kVein: return {0.5f + 0.5f * FractalNoise(p / 5.f, 3, seed + 31), 0, 0, 0};
    case SynthMaterial::kUreter: return {0.5f + 0.5f * FractalNoise(p / 4.f, 3, seed + 41), 0, 0, 0};
    case SynthMaterial::kFat:
      return {FractalNoise(p / 30.f, 1, seed + 54), FractalNoise(p / 30.f, 1, seed + 55),
              FractalNoise(p / 45.f, 2, seed + 53), 0};
    case SynthMaterial::kInstrument:
      return {0.5f + 0.5f * FractalNoise(Eigen::Vector3f(p.x() / 40.f, p.y() * 2.f, p.z() * 2.f), 2, seed + 61), 0,
              0, 0};
  }
  return Eigen::Vector4f::Zero();
}

SynthAlbedo MaterialAlbedo(SynthMaterial material, const Eigen::Vector3f& p, uint32_t seed) {
  return MaterialAlbedo(material, p, MaterialLowFrequency(material, p, seed), seed);
}

SynthAlbedo MaterialAlbedo(SynthMaterial material, const Eigen::Vector3f& p, const Eigen::Vector4f& low,
                           uint32_t seed) {
  SynthAlbedo out;
  switch (material) {
    case SynthMaterial::kParenchyma: {
      const Eigen::Vector3f warp(low[0], low[1], 0.f);
      Eigen::Vector3f c = Mix({0.42f, 0.12f, 0.11f}, {0.66f, 0.30f, 0.22f}, std::clamp(low[2], 0.f, 1.f));
      c *= 1.f + 0.14f * FractalNoise(p / 1.6f, 2, seed + 4);
      c = Mix(c, {0.86f, 0.70f, 0.42f}, 0.75f * SmoothStep(0.30f, 0.65f, low[3]));
      const float vessels = Ridge(p / 8.f + 1.5f * warp, seed + 6, 0.06f);
      const float capillaries = Ridge(p / 3.5f + warp, seed + 7, 0.05f);
      c = Mix(c, {0.28f, 0.04f, 0.09f}, 0.75f * vessels);
      c = Mix(c, {0.40f, 0.08f, 0.10f}, 0.40f * capillaries);
      out.rgb = c;
      out.specular = 0.5f;
      out.shininess = 160.f;
      break;
    }
    case SynthMaterial::kTumour: {
      const CellularSample cell = CellularNoise(p / 4.f, seed + 11);
      Eigen::Vector3f c = Mix({0.70f, 0.48f, 0.30f}, {0.90f, 0.72f, 0.45f}, std::clamp(low[0], 0.f, 1.f));
      c *= 0.75f + 0.25f * SmoothStep(0.f, 0.35f, cell.f2 - cell.f1);
      c = Mix(c, {0.55f, 0.15f, 0.12f}, 0.6f * Ridge(p / 6.f, seed + 13, 0.05f));
      out.rgb = c;
      out.specular = 0.4f;
      out.shininess = 100.f;
      break;
    }
    case SynthMaterial::kArtery: {
      out.rgb = Mix({0.66f, 0.22f, 0.22f}, {0.86f, 0.42f, 0.38f}, std::clamp(low[0], 0.f, 1.f));
      out.rgb = Mix(out.rgb, {0.45f, 0.06f, 0.08f}, 0.5f * Ridge(p / 3.f, seed + 22, 0.06f));
      out.specular = 0.5f;
      out.shininess = 120.f;
      break;
    }
    case SynthMaterial::kVein: {
      out.rgb = Mix({0.22f, 0.14f, 0.33f}, {0.40f, 0.28f, 0.52f}, std::clamp(low[0], 0.f, 1.f));
      out.rgb *= 1.f + 0.1f * GradientNoise(p / 1.5f, seed + 32);
      out.specular = 0.55f;
      out.shininess = 140.f;
      break;
    }
    case SynthMaterial::kUreter: {
      out.rgb = Mix({0.76f, 0.66f, 0.52f}, {0.92f, 0.84f, 0.70f}, std::clamp(low[0], 0.f, 1.f));
      out.rgb = Mix(out.rgb, {0.62f, 0.16f, 0.14f}, 0.7f * Ridge(p / 2.5f, seed + 42, 0.05f));
      out.specular = 0.4f;
      out.shininess = 100.f;
      break;
    }
    case SynthMaterial::kFat: {
      const Eigen::Vector3f warp(low[0], low[1], 0.f);
      const CellularSample cell = CellularNoise(p / 8.f + 0.6f * warp, seed + 51);
      Eigen::Vector3f c = Mix({0.93f, 0.78f, 0.40f}, {0.80f, 0.60f, 0.30f}, cell.cell_id);
      const float border = 1.f - SmoothStep(0.f, 0.18f, cell.f2 - cell.f1);
      c = Mix(c, {0.76f, 0.48f, 0.32f}, 0.5f * border);
      c *= 0.9f + 0.2f * static_cast<float>(static_cast<int>(cell.cell_id * 7919.f) % 16) / 15.f;
      c = Mix(c, {0.82f, 0.50f, 0.44f}, 0.8f * SmoothStep(0.05f, 0.45f, low[2]));
      c = Mix(c, {0.58f, 0.08f, 0.08f}, 0.8f * Ridge(p / 22.f + warp, seed + 56, 0.05f));
      c = Mix(c, {0.66f, 0.16f, 0.14f}, 0.5f * Ridge(p / 8.f + warp, seed + 57, 0.05f));
      out.rgb = c;
      out.specular = 0.2f;
      out.shininess = 60.f;
      break;
    }
    case SynthMaterial::kInstrument: {
      const float band = (p.x() > 12.f && p.x() < 18.f) ? 0.35f : 1.f;  // dark ring near the tip
      out.rgb = Eigen::Vector3f::Constant((0.45f + 0.2f * low[0]) * band);
      out.specular = 0.9f;
      out.shininess = 70.f;
      break;
    }
  }
  out.rgb = out.rgb.cwiseMax(0.f).cwiseMin(1.f);
  return out;
}

}  // namespace twinlabel
