// The one definition of the pose errors (tracking/pose_errors.h, docs/metrics.md): translation at the twin's
// centroid rather than the mesh file's origin, geodesic rotation, mean vertex distance; and the trainer's Python
// (tools/train/pose_errors.py) gives the same figures on the same poses.
#include "tracking/pose_errors.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "assets/mesh_io.h"
#include "assets/synth_kidney.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// A kidney twin whose mesh lies far from its file's origin, as scanner-coordinate meshes do.
PatientTwin FarFromOrigin(const Eigen::Vector3d& offset) {
  SynthKidneyOptions o;
  o.seed = 11;
  PatientTwin twin = MakeSynthKidney(o).twin;
  for (TwinStructure& s : twin.structures)
    for (auto& p : s.mesh.positions) p += offset.cast<float>();
  return twin;
}

TEST(PoseErrors, TranslationIsTakenAtTheCentroidAndTheFileOriginFigureIsSeparate) {
  const PatientTwin twin = FarFromOrigin(Eigen::Vector3d(0, 0, 880));
  const Eigen::Vector3d c = twin.Centroid();
  ASSERT_GT(c.norm(), 800);
  const Rigid3 label(Eigen::Matrix3d::Identity(), Eigen::Vector3d(5, -3, 150));
  // A 4 degree turn about the organ's centroid: the organ stays put, the file origin swings by ~61 mm.
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(4.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Rigid3 about_centroid = label * Rigid3(turn, c - turn * c);
  const PoseError e = ComparePoses(twin, about_centroid, label);
  EXPECT_NEAR(e.translation_mm, 0.0, 1e-9);
  EXPECT_NEAR(e.rotation_deg, 4.0, 1e-9);
  EXPECT_NEAR(e.origin_translation_mm, 2 * c.norm() * std::sin(2.0 * M_PI / 180), 1e-6);
  EXPECT_GT(e.vertex_mm, 0.1);
  EXPECT_LT(e.vertex_mm, 10.0);  // the kidney's own size, not its distance from the origin
  // The vertex error is the mean over every vertex of the parenchyma.
  const PoseErrorReference ref = MakePoseErrorReference(twin);
  EXPECT_EQ(ref.vertices.size(), twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))]
                                     .mesh.positions.size());
  EXPECT_NEAR(e.vertex_mm, MeanVertexDistanceMm(twin, about_centroid, label), 1e-12);
  // A pure shift moves everything by it.
  const Rigid3 shifted(label.rotation, label.translation + Eigen::Vector3d(3, 4, 0));
  const PoseError s = ComparePoses(ref, shifted, label);
  EXPECT_NEAR(s.translation_mm, 5.0, 1e-9);
  EXPECT_NEAR(s.origin_translation_mm, 5.0, 1e-9);
  EXPECT_NEAR(s.vertex_mm, 5.0, 1e-9);
  EXPECT_NEAR(s.rotation_deg, 0.0, 1e-9);
}

std::vector<double> Row(const Rigid3& p) {
  const auto r = p.RotationRowMajor();
  std::vector<double> v(r.begin(), r.end());
  for (int i = 0; i < 3; ++i) v.push_back(p.translation[i]);
  return v;
}

TEST(PoseErrors, PythonTrainerAgreesWithCpp) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no numpy (Debian: python3-numpy)";
  const fs::path dir = fs::temp_directory_path() / ("twinlabel_pose_errors_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const PatientTwin twin = FarFromOrigin(Eigen::Vector3d(-40, 25, 300));
  const TriangleMesh& mesh = twin.structures[static_cast<size_t>(twin.FindRole(StructureRole::kParenchyma))].mesh;
  ASSERT_TRUE(SavePly((dir / "ref.ply").string(), mesh, true).ok());
  const PoseErrorReference ref = MakePoseErrorReference(twin);

  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  nlohmann::json pairs = {{"predicted", nlohmann::json::array()}, {"label", nlohmann::json::array()}};
  std::vector<PoseError> expected;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Rigid3 label(Eigen::AngleAxisd(0.8 * n(rng), axis).toRotationMatrix(),
                       Eigen::Vector3d(10 * n(rng), 10 * n(rng), 150 + 20 * n(rng)));
    // Errors from tiny to large (up to ~170 degrees, where the geodesic angle is most delicate).
    const double angle = i == 0 ? 0.0 : (i < 11 ? 0.3 * i * std::abs(n(rng)) : 2.97);
    const Rigid3 predicted =
        Rigid3(Eigen::AngleAxisd(angle, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()).toRotationMatrix(),
               Eigen::Vector3d(5 * n(rng), 5 * n(rng), 5 * n(rng))) * label;
    pairs["predicted"].push_back(Row(predicted));
    pairs["label"].push_back(Row(label));
    expected.push_back(ComparePoses(ref, predicted, label));
  }
  std::ofstream((dir / "pairs.json").string()) << pairs.dump();
  // The centroid goes over exactly (17 significant digits).
  char centroid[160];
  std::snprintf(centroid, sizeof centroid, "%.17g %.17g %.17g", ref.centroid.x(), ref.centroid.y(), ref.centroid.z());
  const std::string exact = "/usr/bin/python3 '" + std::string(TWINLABEL_SOURCE_DIR) +
                            "/tools/train/pose_errors.py' --ply '" + (dir / "ref.ply").string() + "' --centroid " +
                            centroid + " --poses '" + (dir / "pairs.json").string() + "'";
  FILE* p = ::popen(exact.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  while (size_t k = std::fread(buf, 1, sizeof buf, p)) out.append(buf, k);
  ASSERT_EQ(::pclose(p), 0) << out;
  fs::remove_all(dir);
  const nlohmann::json got = nlohmann::json::parse(out);
  for (size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE("pair " + std::to_string(i));
    EXPECT_NEAR(got["translation_mm"][i].get<double>(), expected[i].translation_mm, 1e-6);
    EXPECT_NEAR(got["rotation_deg"][i].get<double>(), expected[i].rotation_deg, 1e-5);
    EXPECT_NEAR(got["vertex_mm"][i].get<double>(), expected[i].vertex_mm, 1e-6);
    EXPECT_NEAR(got["origin_translation_mm"][i].get<double>(), expected[i].origin_translation_mm, 1e-6);
  }
  EXPECT_GT(expected.back().rotation_deg, 160.0);
  EXPECT_GT(expected[5].translation_mm, 0.5);
}

}  // namespace
}  // namespace twinlabel
