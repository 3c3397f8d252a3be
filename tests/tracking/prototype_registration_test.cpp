// Twin -> prototype registration: twins made from the prototype (random rigid motion, noise, cropping, 0.9-1.1
// scale) recover the rigid transform; synthetic patients register with reported RMS; PCA + ICP alignment; NR-ICP.
#include "tracking/prototype_registration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "assets/synth_kidney.h"

namespace twinlabel {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

const TriangleMesh& Parenchyma(const PatientTwin& twin) {
  return twin.structures[twin.FindRole(StructureRole::kParenchyma)].mesh;
}

Rigid3 RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(-100, 100);
  const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return Rigid3(q.normalized(), Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

// twin = twin_from_prototype * (scale * p + noise), with the faces beyond a plane across one pole removed.
TriangleMesh MakeTwin(const TriangleMesh& proto, const Rigid3& twin_from_prototype, double scale, double noise_mm,
                      double crop_x, std::mt19937& rng) {
  std::normal_distribution<double> n(0, noise_mm);
  TriangleMesh out = proto;
  out.normals.clear();
  std::vector<bool> cut(out.NumVertices(), false);
  for (size_t i = 0; i < out.NumVertices(); ++i) {
    const Eigen::Vector3d p = out.positions[i].cast<double>();
    cut[i] = crop_x > 0 ? p.x() > crop_x : (crop_x < 0 && p.x() < crop_x);
    const Eigen::Vector3d q = scale * p + Eigen::Vector3d(n(rng), n(rng), n(rng));
    out.positions[i] = (twin_from_prototype * q).cast<float>();
  }
  std::vector<std::array<uint32_t, 3>> kept;
  for (const auto& f : out.faces)
    if (!cut[f[0]] && !cut[f[1]] && !cut[f[2]]) kept.push_back(f);
  out.faces = kept;
  return out;
}

void RunPerturbedTwins(bool cropped) {
  const TriangleMesh proto = Parenchyma(MakePrototypeKidney());
  std::mt19937 rng(20240609);
  std::uniform_real_distribution<double> scale_draw(0.9, 1.1);
  PrototypeRegistrationOptions options;
  options.non_rigid = false;
  double worst_deg = 0, worst_mm = 0, worst_origin_mm = 0, worst_rms = 0;
  const auto start = std::chrono::steady_clock::now();
  const int cases = 12;
  for (int k = 0; k < cases; ++k) {
    const Rigid3 twin_from_prototype = RandomPose(rng);
    const double scale = k == 0 ? 0.9 : k == 1 ? 1.1 : scale_draw(rng);
    // Cropped twins lose the cap beyond 70 % of a pole's half-length (about 8 % of the surface).
    const double crop = cropped ? (k % 2 == 0 ? 38.0 : -38.0) : 0.0;
    const TriangleMesh twin = MakeTwin(proto, twin_from_prototype, scale, 0.3, crop, rng);
    auto r = RegisterToPrototype(twin, proto, options);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const Rigid3 truth = twin_from_prototype.Inverse();
    const double deg = RotationDistance(truth, r->prototype_from_twin) * kDeg;
    // Translation is judged at the organ: the twin frame's origin lies up to 170 mm away here (as a CT scanner's
    // origin does), where any rotation error is multiplied by that lever.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const auto& v : twin.positions) centre += v.cast<double>();
    centre /= static_cast<double>(twin.NumVertices());
    const double mm = (r->prototype_from_twin * centre - truth * centre).norm();
    const double origin_mm = TranslationDistance(truth, r->prototype_from_twin);
    EXPECT_LT(deg, 1.0) << "case " << k << " scale " << scale << " crop " << crop;
    EXPECT_LT(mm, 1.0) << "case " << k << " scale " << scale << " crop " << crop;
    worst_deg = std::max(worst_deg, deg);
    worst_mm = std::max(worst_mm, mm);
    worst_origin_mm = std::max(worst_origin_mm, origin_mm);
    worst_rms = std::max(worst_rms, r->rigid_rms);
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ figures ] %d perturbed prototypes (noise 0.3 mm, scale 0.9-1.1%s): worst rotation %.3f deg, "
              "worst translation %.3f mm at the organ's centre (%.3f mm at the twin frame's origin), worst "
              "symmetric RMS %.2f mm, %.0f ms per twin\n",
              cases, cropped ? ", cropped" : "", worst_deg, worst_mm, worst_origin_mm, worst_rms, ms / cases);
}

TEST(PrototypeRegistration, RecoversRigidTransformsOfPerturbedPrototypes) { RunPerturbedTwins(false); }

// A pole cap cropped away (the CT's field of view): hypotheses scored on trimmed distances, the close ones refined
// in full, and the scale estimated across the long axis only (before, 6 of 12 came back 180 deg off).
TEST(PrototypeRegistration, RecoversRigidTransformsOfCroppedPrototypes) { RunPerturbedTwins(true); }

TEST(PrototypeRegistration, MirroredTwinNeedsTheMirrorOption) {
  const TriangleMesh proto = Parenchyma(MakePrototypeKidney());
  std::mt19937 rng(7);
  TriangleMesh right = proto;
  for (auto& p : right.positions) p.y() = -p.y();
  for (auto& f : right.faces) std::swap(f[1], f[2]);
  right.normals.clear();
  const Rigid3 pose = RandomPose(rng);
  for (auto& p : right.positions) p = (pose * p.cast<double>()).cast<float>();
  PrototypeRegistrationOptions options;
  options.non_rigid = false;
  auto plain = RegisterToPrototype(right, proto, options);
  options.mirror_twin = true;
  auto mirrored = RegisterToPrototype(right, proto, options);
  ASSERT_TRUE(plain.ok() && mirrored.ok());
  EXPECT_TRUE(mirrored->mirrored);
  EXPECT_NEAR(mirrored->mirror_linear.determinant(), -1.0, 1e-9);
  std::printf("[ figures ] right kidney vs left prototype: symmetric RMS %.2f mm mirrored, %.2f mm not\n",
              mirrored->rigid_rms, plain->rigid_rms);
  // The procedural prototype is symmetric front to back, so its mirror image fits either way; both must fit.
  EXPECT_LT(mirrored->rigid_rms, 1.2);
  EXPECT_LT(plain->rigid_rms, 1.2);
}

TEST(PrototypeRegistration, SyntheticPatientsRegisterWithReportedRms) {
  const TriangleMesh proto = Parenchyma(MakePrototypeKidney());
  PrototypeRegistrationOptions options;
  for (uint32_t seed = 2; seed <= 4; ++seed) {
    SynthKidneyOptions so;
    so.seed = seed;
    so.parenchyma_subdivisions = 4;
    const TriangleMesh twin = Parenchyma(MakeSynthKidney(so).twin);
    auto r = RegisterToPrototype(twin, proto, options);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_TRUE(r->has_nonrigid);
    // The generator builds every twin in the prototype's frame, so the rigid part is near the identity.
    const double deg = RotationDistance(Rigid3::Identity(), r->prototype_from_twin) * kDeg;
    const double mm = TranslationDistance(Rigid3::Identity(), r->prototype_from_twin);
    std::printf("[ figures ] patient seed %u: rigid symmetric RMS %.2f mm (coarse %.2f, forward %.2f, backward %.2f), "
                "non-rigid RMS %.2f -> %.2f mm in %d iterations, rigid part %.2f deg %.2f mm from identity, %.0f ms\n",
                seed, r->rigid_rms, r->coarse_rms, r->forward_rms, r->backward_rms, r->nonrigid.rms_before,
                r->nonrigid.rms_after, r->nonrigid.iterations, deg, mm, r->time_ms);
    EXPECT_LT(deg, 8.0);
    EXPECT_LT(mm, 6.0);
    EXPECT_LT(r->rigid_rms, 6.0);
    EXPECT_LT(r->nonrigid.rms_after, 0.6 * r->nonrigid.rms_before);
    EXPECT_EQ(r->twin_vertex_distance_mm.size(), twin.NumVertices());
  }
}

TEST(PrototypeRegistration, NonRigidFitsAStretchedCopy) {
  const TriangleMesh proto = Parenchyma(MakePrototypeKidney());
  std::vector<Eigen::Vector3d> target;
  for (const auto& v : proto.positions) target.push_back(Eigen::Vector3d(1.06 * v.x(), 0.95 * v.y(), v.z()));
  auto r = RegisterNonRigid(proto, target);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::printf("[ figures ] NR-ICP on a stretched prototype: RMS %.2f -> %.2f mm\n", r->rms_before, r->rms_after);
  EXPECT_LT(r->rms_after, 0.4 * r->rms_before);
  EXPECT_EQ(r->deformed.size(), proto.NumVertices());
}

TEST(PrototypeRegistration, AlignRecoversAPoseWithoutInitialGuess) {
  SynthKidneyOptions so;
  so.seed = 5;
  so.parenchyma_subdivisions = 4;
  const PatientTwin twin = MakeSynthKidney(so).twin;
  std::vector<Eigen::Vector3d> source;
  for (const auto& s : twin.structures)
    for (const auto& p : s.mesh.positions) source.push_back(p.cast<double>());
  std::mt19937 rng(11);
  double worst_deg = 0, worst_mm = 0;
  for (int k = 0; k < 3; ++k) {
    const Rigid3 truth = RandomPose(rng);
    const std::vector<Eigen::Vector3d> target = [&] {
      std::vector<Eigen::Vector3d> t;
      for (const auto& p : source) t.push_back(truth * p);
      return t;
    }();
    auto r = AlignPointSets(source, target);
    ASSERT_TRUE(r.ok()) << r.status().message();
    worst_deg = std::max(worst_deg, RotationDistance(truth, r->target_from_source) * kDeg);
    worst_mm = std::max(worst_mm, TranslationDistance(truth, r->target_from_source));
  }
  std::printf("[ figures ] register align (PCA + ICP), 3 poses: worst %.3f deg, %.3f mm\n", worst_deg, worst_mm);
  EXPECT_LT(worst_deg, 0.5);
  EXPECT_LT(worst_mm, 0.5);
  EXPECT_FALSE(AlignPointSets({{0, 0, 0}, {1, 1, 1}}, source).ok());
}

TEST(PrototypeRegistration, DistanceColoursRunBlueToRed) {
  const auto c = DistanceColors({0.0, 2.5, 5.0, 50.0}, 5.0);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_TRUE(c[0].isApprox(Eigen::Vector3f(0, 0, 1)));
  EXPECT_TRUE(c[1].isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_TRUE(c[2].isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_TRUE(c[3].isApprox(Eigen::Vector3f(1, 0, 0)));
}

}  // namespace
}  // namespace twinlabel
