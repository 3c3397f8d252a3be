#include "assets/synth_texture.h"

#include <algorithm>
#include <cmath>

namespace twinlabel {
namespace {

inline uint32_t Hash(int32_t x, int32_t y, int32_t z, uint32_t seed) {
  uint32_t h = seed * 0x9E3779B9u;
  h ^= static_cast<uint32_t>(x) * 0x85EBCA6Bu;
  h = (h << 13) | (h >> 19);
  h ^= static_cast<uint32_t>(y) * 0xC2B2AE35u;
  h = (h << 17) | (h >> 15);
  h ^= static_cast<uint32_t>(z) * 0x27D4EB2Fu;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}

inline float Fade(float t) { return t * t * t * (t * (t * 6.f - 15.f) + 10.f); }

inline float Grad(uint32_t h, float x, float y, float z) {
  // The 12 cube-edge directions of improved Perlin noise (4 repeated to fill 16).
  switch (h & 15u) {
    case 0: return x + y;
    case 1: return -x + y;
    case 2: return x - y;
    case 3: return -x - y;
    case 4: return x + z;
    case 5: return -x + z;
    case 6: return x - z;
    case 7: return -x - z;
    case 8: return y + z;
    case 9: return -y + z;
    case 10: return y - z;
    case 11: return -y - z;
    case 12: return x + y;
    case 13: return -y + z;
    case 14: return -x + y;
    default: return -y - z;
  }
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
  const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int32_t ix = static_cast<int32_t>(fx), iy = static_cast<int32_t>(fy), iz = static_cast<int32_t>(fz);
  const float x = p.x() - fx, y = p.y() - fy, z = p.z() - fz;
  const float u = Fade(x), v = Fade(y), w = Fade(z);
  const float n000 = Grad(Hash(ix, iy, iz, seed), x, y, z);
  const float n100 = Grad(Hash(ix + 1, iy, iz, seed), x - 1, y, z);
  const float n010 = Grad(Hash(ix, iy + 1, iz, seed), x, y - 1, z);
  const float n110 = Grad(Hash(ix + 1, iy + 1, iz, seed), x - 1, y - 1, z);
  const float n001 = Grad(Hash(ix, iy, iz + 1, seed), x, y, z - 1);
  const float n101 = Grad(Hash(ix + 1, iy, iz + 1, seed), x - 1, y, z - 1);
  const float n011 = Grad(Hash(ix, iy + 1, iz + 1, seed), x, y - 1, z - 1);
  const float n111 = Grad(Hash(ix + 1, iy + 1, iz + 1, seed), x - 1, y - 1, z - 1);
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
  const int32_t ix = static_cast<int32_t>(std::floor(p.x()));
  const int32_t iy = static_cast<int32_t>(std::floor(p.y()));
  const int32_t iz = static_cast<int32_t>(std::floor(p.z()));
  float d1 = 1e9f, d2 = 1e9f;
  uint32_t best = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const uint32_t h = Hash(ix + dx, iy + dy, iz + dz, seed);
        const float ox = static_cast<float>(h & 1023u) / 1024.f;
        const float oy = static_cast<float>((h >> 10) & 1023u) / 1024.f;
        const float oz = static_cast<float>((h >> 20) & 1023u) / 1024.f;
        const float qx = ix + dx + ox - p.x(), qy = iy + dy + oy - p.y(), qz = iz + dz + oz - p.z();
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
  s.cell_id = static_cast<float>((best >> 8) & 0xFFFFu) / 65536.f;
  return s;
}

SynthAlbedo MaterialAlbedo(SynthMaterial material, const Eigen::Vector3f& p, uint32_t seed) {
  SynthAlbedo out;
  switch (material) {
    case SynthMaterial::kParenchyma: {
      const Eigen::Vector3f warp(FractalNoise(p / 25.f, 2, seed + 1), FractalNoise(p / 25.f, 2, seed + 2), 0.f);
      const float tone = 0.5f + 0.5f * FractalNoise(p / 9.f, 4, seed + 3);
      Eigen::Vector3f c = Mix({0.42f, 0.12f, 0.11f}, {0.66f, 0.30f, 0.22f}, std::clamp(tone, 0.f, 1.f));
      c *= 1.f + 0.14f * FractalNoise(p / 1.6f, 2, seed + 4);
      const float fat = SmoothStep(0.30f, 0.65f, FractalNoise(p / 14.f + Eigen::Vector3f(3.1f, 0, 0), 3, seed + 5));
      c = Mix(c, {0.86f, 0.70f, 0.42f}, 0.75f * fat);
      const float vessels = Ridge(p / 8.f + 1.5f * warp, seed + 6, 0.06f);
      const float capillaries = Ridge(p / 3.5f + warp, seed + 7, 0.05f);
      c = Mix(c, {0.28f, 0.04f, 0.09f}, 0.75f * vessels);
      c = Mix(c, {0.40f, 0.08f, 0.10f}, 0.40f * capillaries);
      out.rgb = c;
      out.specular = 0.35f;
      out.shininess = 45.f;
      break;
    }
    case SynthMaterial::kTumour: {
      const CellularSample cell = CellularNoise(p / 4.f, seed + 11);
      const float mottle = 0.5f + 0.5f * FractalNoise(p / 5.f, 3, seed + 12);
      Eigen::Vector3f c = Mix({0.70f, 0.48f, 0.30f}, {0.90f, 0.72f, 0.45f}, std::clamp(mottle, 0.f, 1.f));
      c *= 0.75f + 0.25f * SmoothStep(0.f, 0.35f, cell.f2 - cell.f1);
      c = Mix(c, {0.55f, 0.15f, 0.12f}, 0.6f * Ridge(p / 6.f, seed + 13, 0.05f));
      out.rgb = c;
      out.specular = 0.30f;
      out.shininess = 35.f;
      break;
    }
    case SynthMaterial::kArtery: {
      const float tone = 0.5f + 0.5f * FractalNoise(p / 4.f, 3, seed + 21);
      out.rgb = Mix({0.66f, 0.22f, 0.22f}, {0.86f, 0.42f, 0.38f}, std::clamp(tone, 0.f, 1.f));
      out.rgb = Mix(out.rgb, {0.45f, 0.06f, 0.08f}, 0.5f * Ridge(p / 3.f, seed + 22, 0.06f));
      out.specular = 0.45f;
      out.shininess = 50.f;
      break;
    }
    case SynthMaterial::kVein: {
      const float tone = 0.5f + 0.5f * FractalNoise(p / 5.f, 3, seed + 31);
      out.rgb = Mix({0.22f, 0.14f, 0.33f}, {0.40f, 0.28f, 0.52f}, std::clamp(tone, 0.f, 1.f));
      out.specular = 0.50f;
      out.shininess = 55.f;
      break;
    }
    case SynthMaterial::kUreter: {
      const float tone = 0.5f + 0.5f * FractalNoise(p / 4.f, 3, seed + 41);
      out.rgb = Mix({0.76f, 0.66f, 0.52f}, {0.92f, 0.84f, 0.70f}, std::clamp(tone, 0.f, 1.f));
      out.rgb = Mix(out.rgb, {0.62f, 0.16f, 0.14f}, 0.7f * Ridge(p / 2.5f, seed + 42, 0.05f));
      out.specular = 0.35f;
      out.shininess = 40.f;
      break;
    }
    case SynthMaterial::kFat: {
      const CellularSample cell = CellularNoise(p / 6.f, seed + 51);
      Eigen::Vector3f c = Mix({0.93f, 0.78f, 0.38f}, {0.80f, 0.60f, 0.28f}, cell.cell_id);
      const float border = 1.f - SmoothStep(0.f, 0.22f, cell.f2 - cell.f1);
      c = Mix(c, {0.72f, 0.42f, 0.30f}, 0.65f * border);
      c *= 1.f + 0.12f * FractalNoise(p / 2.f, 2, seed + 52);
      const float peritoneum = SmoothStep(0.05f, 0.45f, FractalNoise(p / 45.f, 3, seed + 53));
      c = Mix(c, {0.82f, 0.50f, 0.44f}, 0.8f * peritoneum);
      const Eigen::Vector3f warp(FractalNoise(p / 30.f, 2, seed + 54), FractalNoise(p / 30.f, 2, seed + 55), 0.f);
      c = Mix(c, {0.58f, 0.08f, 0.08f}, 0.8f * Ridge(p / 22.f + warp, seed + 56, 0.05f));
      c = Mix(c, {0.66f, 0.16f, 0.14f}, 0.5f * Ridge(p / 8.f + warp, seed + 57, 0.05f));
      out.rgb = c;
      out.specular = 0.25f;
      out.shininess = 30.f;
      break;
    }
    case SynthMaterial::kInstrument: {
      const float brushed = 0.5f + 0.5f * FractalNoise(Eigen::Vector3f(p.x() / 40.f, p.y() * 2.f, p.z() * 2.f), 2,
                                                        seed + 61);
      const float band = (p.x() > 12.f && p.x() < 18.f) ? 0.35f : 1.f;  // dark ring near the tip
      out.rgb = Eigen::Vector3f::Constant((0.45f + 0.2f * brushed) * band);
      out.specular = 0.9f;
      out.shininess = 70.f;
      break;
    }
  }
  out.rgb = out.rgb.cwiseMax(0.f).cwiseMin(1.f);
  return out;
}

}  // namespace twinlabel
