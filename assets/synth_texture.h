#pragma once
// Procedural solid textures for synthetic scenes. Everything is a function of a 3D point (mm) in the frame of the
// surface it colours (twin frame for organs, world frame for background tissue), so texture moves rigidly with
// the surface and gives trackable features. Deterministic for a seed.
#include <Eigen/Core>
#include <cstdint>

namespace twinlabel {

// Gradient (Perlin-style) noise in about [-1, 1], smooth (C2), unit lattice spacing.
float GradientNoise(const Eigen::Vector3f& p, uint32_t seed);
// Fractal sum of `octaves` gradient-noise octaves, the first at unit frequency, each doubling the frequency and
// halving the amplitude; normalised to about [-1, 1].
float FractalNoise(const Eigen::Vector3f& p, int octaves, uint32_t seed);

// Cellular (Worley) noise at unit cell size: distances to the nearest and second nearest feature point and an
// id in [0, 1) of the nearest cell.
struct CellularSample {
  float f1 = 0;
  float f2 = 0;
  float cell_id = 0;
};
CellularSample CellularNoise(const Eigen::Vector3f& p, uint32_t seed);

// Surface kinds with their own procedural appearance.
enum class SynthMaterial { kParenchyma, kTumour, kArtery, kVein, kUreter, kFat, kInstrument };

// Linear RGB albedo (0-1) and specular strength of a material at point p (mm, the surface's own frame).
struct SynthAlbedo {
  Eigen::Vector3f rgb = Eigen::Vector3f::Constant(0.5f);
  float specular = 0.2f;   // peak specular reflectance
  float shininess = 30.f;  // Blinn-Phong exponent
};
SynthAlbedo MaterialAlbedo(SynthMaterial material, const Eigen::Vector3f& p, uint32_t seed);

// The slowly varying part of a material's texture at p (up to four scalars), smooth at the scale of mesh
// triangles, so renderers may compute it at the vertices once and interpolate it.
Eigen::Vector4f MaterialLowFrequency(SynthMaterial material, const Eigen::Vector3f& p, uint32_t seed);
// The albedo from the point and its low-frequency part (exact or interpolated); MaterialAlbedo(m, p, seed) is
// MaterialAlbedo(m, p, MaterialLowFrequency(m, p, seed), seed).
SynthAlbedo MaterialAlbedo(SynthMaterial material, const Eigen::Vector3f& p, const Eigen::Vector4f& low,
                           uint32_t seed);

}  // namespace twinlabel
