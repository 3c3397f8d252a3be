#include "core/twin.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/mesh_primitives.h"

namespace twinlabel {
namespace {

PatientTwin MakeTwin() {
  PatientTwin twin;
  twin.name = "test";
  TwinStructure kidney;
  kidney.name = "kidney";
  kidney.role = StructureRole::kParenchyma;
  kidney.mesh = MakeEllipsoid(Eigen::Vector3d(50, 30, 25), 8);
  for (auto& p : kidney.mesh.positions) p += Eigen::Vector3f(1, 2, 3);
  TwinStructure tumour;
  tumour.name = "tumour";
  tumour.role = StructureRole::kTumour;
  tumour.mesh = MakeBox(Eigen::Vector3d(10, 10, 10));
  for (auto& p : tumour.mesh.positions) p += Eigen::Vector3f(60, 0, 0);
  twin.structures = {kidney, tumour};
  return twin;
}

TEST(TwinTest, RoleNamesRoundTrip) {
  for (StructureRole role : {StructureRole::kParenchyma, StructureRole::kTumour, StructureRole::kArtery,
                             StructureRole::kVein, StructureRole::kUrinaryTract, StructureRole::kOther}) {
    EXPECT_EQ(RoleFromName(RoleName(role)), role) << RoleName(role);
  }
  EXPECT_STREQ(RoleName(StructureRole::kUrinaryTract), "urinary_tract");
}

TEST(TwinTest, RoleFromCommonNames) {
  EXPECT_EQ(RoleFromName("Tumor"), StructureRole::kTumour);
  EXPECT_EQ(RoleFromName("tumors.vtk"), StructureRole::kTumour);
  EXPECT_EQ(RoleFromName("liver_tumours"), StructureRole::kTumour);
  EXPECT_EQ(RoleFromName("Kidney"), StructureRole::kParenchyma);
  EXPECT_EQ(RoleFromName("liver"), StructureRole::kParenchyma);
  EXPECT_EQ(RoleFromName("Renal Artery"), StructureRole::kArtery);
  EXPECT_EQ(RoleFromName("arteries"), StructureRole::kArtery);
  EXPECT_EQ(RoleFromName("renal-vein"), StructureRole::kVein);
  EXPECT_EQ(RoleFromName("portal_vein"), StructureRole::kVein);
  EXPECT_EQ(RoleFromName("hepatic veins"), StructureRole::kVein);
  EXPECT_EQ(RoleFromName("URETER"), StructureRole::kUrinaryTract);
  EXPECT_EQ(RoleFromName("collecting system"), StructureRole::kUrinaryTract);
  EXPECT_EQ(RoleFromName("gallbladder"), StructureRole::kOther);
  EXPECT_EQ(RoleFromName(""), StructureRole::kOther);
}

TEST(TwinTest, CountsFindAndBounds) {
  const PatientTwin twin = MakeTwin();
  ASSERT_TRUE(twin.Validate().ok()) << twin.Validate().message();
  EXPECT_EQ(twin.NumFaces(), 20u * 64 + 12);
  EXPECT_EQ(twin.NumVertices(), twin.structures[0].mesh.NumVertices() + 8);
  EXPECT_EQ(twin.FindRole(StructureRole::kTumour), 1);
  EXPECT_EQ(twin.FindRole(StructureRole::kVein), -1);
  EXPECT_EQ(twin.FindName("kidney"), 0);
  EXPECT_EQ(twin.FindName("spleen"), -1);
  const BoundingBox b = twin.Bounds();
  EXPECT_NEAR(b.max.x(), 65.0, 1e-5);
  EXPECT_NEAR(b.min.x(), -49.0, 1e-3);
}

TEST(TwinTest, CentroidPrefersParenchyma) {
  PatientTwin twin = MakeTwin();
  EXPECT_NEAR((twin.Centroid() - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-4);
  twin.structures[0].role = StructureRole::kOther;
  // Both closed: volume-weighted over the union, pulled towards the box at x = 60.
  const double v0 = twin.structures[0].mesh.SignedVolume(), v1 = 1000.0;
  const double expected_x = (v0 * 1.0 + v1 * 60.0) / (v0 + v1);
  EXPECT_NEAR(twin.Centroid().x(), expected_x, 1e-3);
}

TEST(TwinTest, ValidateReportsStructure) {
  PatientTwin twin = MakeTwin();
  twin.structures[1].mesh.positions[2].z() = std::numeric_limits<float>::quiet_NaN();
  Status s = twin.Validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("tumour"), std::string::npos) << s.message();

  PatientTwin empty;
  EXPECT_FALSE(empty.Validate().ok());

  PatientTwin bad_opacity = MakeTwin();
  bad_opacity.structures[0].opacity = 1.5f;
  EXPECT_FALSE(bad_opacity.Validate().ok());

  PatientTwin no_faces = MakeTwin();
  no_faces.structures[0].mesh.faces.clear();
  EXPECT_FALSE(no_faces.Validate().ok());
}

}  // namespace
}  // namespace twinlabel
