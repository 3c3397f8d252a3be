#include "assets/synth_kidney.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "assets/synth_geometry.h"
#include "assets/synth_texture.h"

namespace twinlabel {
namespace {

// Portable uniform draws (std::uniform_real_distribution differs between standard libraries).
class Draw {
 public:
  explicit Draw(uint32_t seed) : rng_(seed * 2654435761u + 12345u) {}
  double Uniform(double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(rng_() >> 5) / 134217728.0); }
  // A symmetric perturbation in [-amplitude, amplitude], or zero for the mean shape.
  double Jitter(double amplitude) { return mean_ ? 0.0 : Uniform(-amplitude, amplitude); }
  Eigen::Vector3d Jitter3(double amplitude) { return {Jitter(amplitude), Jitter(amplitude), Jitter(amplitude)}; }
  size_t Index(size_t n) { return static_cast<size_t>(rng_() % n); }
  void SetMean(bool mean) { mean_ = mean; }

 private:
  std::mt19937 rng_;
  bool mean_ = false;
};

struct ParenchymaShape {
  double a = 55, b = 30, c = 15;  // semi-axes (mm)
  double asymmetry = 0.06;        // upper pole wider by this fraction
  double lobulation = 0.015;      // radial noise amplitude (fraction)
  double hilum_x = 0.0;           // hilum position along the long axis (unit-sphere coordinate)
  double hilum_depth = 0.55;      // radial dent at the hilum centre (fraction)
  double bend_mm = 8.0;           // medial displacement of the poles
  uint32_t noise_seed = 7;

  Eigen::Vector3f Warp(const Eigen::Vector3f& u) const {
    const double ux = u.x(), uy = u.y(), uz = u.z();
    Eigen::Vector3d e(a * ux, b * (1.0 + asymmetry * ux) * uy, c * uz);
    e *= 1.0 + lobulation * FractalNoise(1.8f * u, 2, noise_seed);
    const double medial = std::clamp((-uy - 0.1) / 0.6, 0.0, 1.0);
    const double smooth_medial = medial * medial * (3 - 2 * medial);
    const double g = std::exp(-0.5 * std::pow((ux - hilum_x) / 0.26, 2)) * std::exp(-0.5 * std::pow(uz / 0.5, 2));
    e *= 1.0 - hilum_depth * g * smooth_medial;
    e.y() -= bend_mm * std::pow(e.x() / a, 2);
    return e.cast<float>();
  }
};

TriangleMesh MakeLumpySphere(const Eigen::Vector3d& centre, double radius, uint32_t seed) {
  TriangleMesh mesh = MakeIcosphere(3);
  WarpVertices(&mesh, [&](const Eigen::Vector3f& u) {
    const float r = static_cast<float>(radius) * (1.f + 0.1f * FractalNoise(1.5f * u, 2, seed));
    return Eigen::Vector3f(centre.cast<float>() + r * u);
  });
  return mesh;
}

struct Placement {
  Eigen::Vector3d centre;
  double radius;
};

// An exophytic tumour: a sphere centred slightly outside an anterior or lateral surface point.
Placement PlaceExophytic(const TriangleMesh& parenchyma, const std::vector<Eigen::Vector3f>& dirs, Draw& draw) {
  std::vector<size_t> candidates;
  for (size_t i = 0; i < dirs.size(); ++i) {
    const Eigen::Vector3f& u = dirs[i];
    if (std::abs(u.x()) < 0.6f && u.y() > -0.2f && u.z() < -0.25f) candidates.push_back(i);
  }
  const size_t v = candidates[draw.Index(candidates.size())];
  const double radius = draw.Uniform(9.0, 14.0);
  const Eigen::Vector3d n = parenchyma.normals[v].cast<double>().normalized();
  return {parenchyma.positions[v].cast<double>() + 0.3 * radius * n, radius};
}

// An endophytic tumour: fully inside, its top about 2 mm below the surface, away from the exophytic one.
Placement PlaceEndophytic(const TriangleMesh& parenchyma, const std::vector<Eigen::Vector3f>& dirs,
                          const Placement& exophytic, Draw& draw) {
  std::vector<size_t> candidates;
  for (size_t i = 0; i < dirs.size(); ++i) {
    const Eigen::Vector3f& u = dirs[i];
    if (std::abs(u.x()) < 0.7f && u.y() > -0.3f) candidates.push_back(i);
  }
  double radius = draw.Uniform(6.0, 9.0);
  for (int attempt = 0; attempt < 400; ++attempt) {
    if (attempt > 0 && attempt % 100 == 0) radius *= 0.8;
    const size_t v = candidates[draw.Index(candidates.size())];
    const Eigen::Vector3d n = parenchyma.normals[v].cast<double>().normalized();
    const Eigen::Vector3d centre = parenchyma.positions[v].cast<double>() - (radius + 2.0) * n;
    if ((centre - exophytic.centre).norm() < exophytic.radius + radius + 10.0) continue;
    if (MinVertexDistance(parenchyma, centre) < radius * 1.12 + 1.0) continue;
    if (!PointInsideMesh(parenchyma, centre)) continue;
    return {centre, radius};
  }
  throw std::logic_error("synthetic kidney: no room for the endophytic tumour");
}

// Start points of the hilum tubes: inside the parenchyma, behind the hilum opening.
Eigen::Vector3d InsideStart(const TriangleMesh& parenchyma, const Eigen::Vector3d& hilum, const Eigen::Vector3d& offset) {
  for (double f = 0.35; f <= 0.95; f += 0.1) {
    const Eigen::Vector3d p = (1.0 - f) * hilum + f * Eigen::Vector3d(hilum.x(), 0, 0) + offset * (1.0 - f);
    if (PointInsideMesh(parenchyma, p) && MinVertexDistance(parenchyma, p) > 4.0) return p;
  }
  return Eigen::Vector3d(hilum.x(), 0, 0);
}

SynthKidney Build(const SynthKidneyOptions& options, bool mean_shape) {
  if (!options.Check()) throw std::invalid_argument("SynthKidneyOptions out of range");
  Draw draw(options.seed);
  draw.SetMean(mean_shape);
  ParenchymaShape shape;
  shape.a *= 1.0 + draw.Jitter(0.10);
  shape.b *= 1.0 + draw.Jitter(0.10);
  shape.c *= 1.0 + draw.Jitter(0.12);
  shape.asymmetry += draw.Jitter(0.05);
  shape.hilum_x += draw.Jitter(0.12);
  shape.hilum_depth += draw.Jitter(0.08);
  shape.bend_mm += draw.Jitter(4.0);
  shape.noise_seed = mean_shape ? 7u : options.seed * 31u + 7u;

  TriangleMesh parenchyma = MakeIcosphere(options.parenchyma_subdivisions);
  const std::vector<Eigen::Vector3f> dirs = parenchyma.positions;
  WarpVertices(&parenchyma, [&](const Eigen::Vector3f& u) { return shape.Warp(u); });
  parenchyma.ComputeVertexNormals();
  const Eigen::Vector3d hilum = shape.Warp(Eigen::Vector3f(static_cast<float>(shape.hilum_x), -1.f, 0.f).normalized())
                                    .cast<double>();

  SynthKidney out;
  out.anatomy.half_size = Eigen::Vector3d(shape.a, shape.b, shape.c);
  out.anatomy.bend_mm = shape.bend_mm;
  out.anatomy.hilum_depth = shape.hilum_depth;
  out.anatomy.hilum_point = hilum;
  PatientTwin& twin = out.twin;
  twin.name = mean_shape ? "prototype_kidney" : "synthetic_kidney_seed" + std::to_string(options.seed);

  auto add = [&twin](std::string name, StructureRole role, TriangleMesh mesh, Eigen::Vector3f color) {
    TwinStructure s;
    s.name = std::move(name);
    s.role = role;
    s.file = s.name + ".ply";
    s.mesh = std::move(mesh);
    s.color = color;
    twin.structures.push_back(std::move(s));
  };
  add("parenchyma", StructureRole::kParenchyma, parenchyma, {0.72f, 0.30f, 0.24f});

  if (options.tumours && !mean_shape) {
    const Placement exo = PlaceExophytic(parenchyma, dirs, draw);
    const Placement endo = PlaceEndophytic(parenchyma, dirs, exo, draw);
    add("tumour_exophytic", StructureRole::kTumour, MakeLumpySphere(exo.centre, exo.radius, options.seed + 101),
        {0.95f, 0.80f, 0.30f});
    add("tumour_endophytic", StructureRole::kTumour, MakeLumpySphere(endo.centre, endo.radius, options.seed + 202),
        {0.95f, 0.60f, 0.15f});
    out.anatomy.has_tumours = true;
    out.anatomy.exophytic_centre = exo.centre;
    out.anatomy.exophytic_radius = exo.radius;
    out.anatomy.endophytic_centre = endo.centre;
    out.anatomy.endophytic_radius = endo.radius;
  }

  // Hilum tubes: artery in the middle, vein anterior (-z), pelvis and ureter posterior (+z).
  const Eigen::Vector3d H = hilum;
  const double r_artery = 3.0 + draw.Jitter(0.5);
  const double r_vein = 5.0 + draw.Jitter(0.8);
  const double r_ureter = 3.0 + draw.Jitter(0.5);
  const double spacing = 1.5;
  {
    std::vector<Eigen::Vector3d> cp = {InsideStart(parenchyma, H, {2, 0, 1}), H + Eigen::Vector3d(3, -12, 1)};
    cp.push_back(H + Eigen::Vector3d(12, -35, 2) + draw.Jitter3(5));
    cp.push_back(H + Eigen::Vector3d(28, -60, 3) + draw.Jitter3(7));
    cp.push_back(H + Eigen::Vector3d(42, -85, 2) + draw.Jitter3(8));
    add("artery", StructureRole::kArtery, MakeTube(SampleSpline(cp, spacing), [&](double) { return r_artery; },
                                                   options.tube_sides),
        {0.90f, 0.20f, 0.20f});
  }
  {
    std::vector<Eigen::Vector3d> cp = {InsideStart(parenchyma, H, {-2, 0, -4}), H + Eigen::Vector3d(-2, -13, -6)};
    cp.push_back(H + Eigen::Vector3d(-4, -40, -9) + draw.Jitter3(5));
    cp.push_back(H + Eigen::Vector3d(0, -70, -11) + draw.Jitter3(7));
    cp.push_back(H + Eigen::Vector3d(8, -98, -9) + draw.Jitter3(8));
    add("vein", StructureRole::kVein, MakeTube(SampleSpline(cp, spacing), [&](double) { return r_vein; },
                                               options.tube_sides),
        {0.25f, 0.30f, 0.85f});
  }
  {
    std::vector<Eigen::Vector3d> cp = {InsideStart(parenchyma, H, {-4, 0, 4}), H + Eigen::Vector3d(-8, -14, 7)};
    cp.push_back(H + Eigen::Vector3d(-25, -28, 9) + draw.Jitter3(4));
    cp.push_back(H + Eigen::Vector3d(-55, -32, 9) + draw.Jitter3(6));
    cp.push_back(H + Eigen::Vector3d(-92, -30, 7) + draw.Jitter3(8));
    // Funnel of the renal pelvis narrowing into the ureter.
    auto radius = [&](double s) {
      const double t = std::clamp(s / 0.25, 0.0, 1.0);
      return r_ureter + (2.0 * r_ureter - r_ureter) * (1.0 - t * t * (3 - 2 * t));
    };
    add("ureter", StructureRole::kUrinaryTract, MakeTube(SampleSpline(cp, spacing), radius, options.tube_sides),
        {0.95f, 0.90f, 0.50f});
  }

  // Twin frame origin at the parenchyma's centroid.
  const Eigen::Vector3d centroid = twin.structures[0].mesh.Centroid();
  for (auto& s : twin.structures) {
    TranslateMesh(&s.mesh, -centroid);
    s.mesh.ComputeVertexNormals();
  }
  out.anatomy.hilum_point -= centroid;
  out.anatomy.exophytic_centre -= out.anatomy.has_tumours ? centroid : Eigen::Vector3d::Zero();
  out.anatomy.endophytic_centre -= out.anatomy.has_tumours ? centroid : Eigen::Vector3d::Zero();
  twin.prototype_from_twin = Rigid3::Identity();
  return out;
}

}  // namespace

bool SynthKidneyOptions::Check() const {
  return parenchyma_subdivisions >= 3 && parenchyma_subdivisions <= 6 && tube_sides >= 6 && tube_sides <= 64;
}

SynthKidney MakeSynthKidney(const SynthKidneyOptions& options) { return Build(options, false); }

PatientTwin MakePrototypeKidney() {
  SynthKidneyOptions options;
  options.tumours = false;
  return Build(options, true).twin;
}

}  // namespace twinlabel
