#include "ui/twin_renderer.h"

#include <gtest/gtest.h>

#include "core/mesh_primitives.h"
#include "core/rasterizer.h"
#include "ui/gl_context.h"

namespace twinlabel::ui {
namespace {

PatientTwin TwoPartTwin() {
  PatientTwin twin;
  TwinStructure kidney;
  kidney.name = "parenchyma";
  kidney.role = StructureRole::kParenchyma;
  kidney.mesh = MakeEllipsoid(Eigen::Vector3d(30, 55, 25), 8);
  kidney.color = Eigen::Vector3f(0.9f, 0.4f, 0.3f);
  twin.structures.push_back(kidney);
  TwinStructure tumour;
  tumour.name = "tumour";
  tumour.role = StructureRole::kTumour;
  tumour.mesh = MakeUvSphere(14, 32, 16);
  for (auto& p : tumour.mesh.positions) p += Eigen::Vector3f(22, 20, -8);
  tumour.color = Eigen::Vector3f(0.2f, 0.8f, 0.3f);
  twin.structures.push_back(tumour);
  TwinStructure box;
  box.name = "artery";
  box.mesh = MakeBox(Eigen::Vector3d(8, 8, 90));
  for (auto& p : box.mesh.positions) p += Eigen::Vector3f(-30, -10, 0);
  box.color = Eigen::Vector3f(0.9f, 0.1f, 0.1f);
  twin.structures.push_back(box);
  return twin;
}

class TwinRendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto ctx = OffscreenGlContext::Create();
    if (!ctx.ok()) GTEST_SKIP() << "no offscreen OpenGL: " << ctx.status().message();
    context_ = std::move(ctx).value();
  }
  std::unique_ptr<OffscreenGlContext> context_;
};

TEST_F(TwinRendererTest, MaskMatchesCpuRasterizer) {
  const PatientTwin twin = TwoPartTwin();
  TwinRenderer renderer;
  renderer.SetTwin(twin);
  EXPECT_EQ(renderer.NumTriangles(), twin.NumFaces());
  const CameraModel cam =
      *CameraModel::FromK((Eigen::Matrix3d() << 612, 0, 301.7, 0, 598, 262.2, 0, 0, 1).finished(), 640, 512);
  const Rigid3 poses[] = {
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -2, 0.5).normalized())),
             Eigen::Vector3d(8, -5, 230)),
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, 1, 0.2).normalized())),
             Eigen::Vector3d(-40, 25, 180)),
      // Partly outside the image.
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(-0.9, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(110, 70, 200)),
  };
  TwinRenderOptions options;
  options.flat = true;
  for (const Rigid3& pose : poses) {
    renderer.Render(cam, pose, options);
    const std::vector<uint8_t> gl_mask = renderer.ReadMask();
    const RasterImage cpu = Rasterize(cam, pose, twin);
    const std::vector<uint8_t> cpu_mask = cpu.Mask();
    ASSERT_EQ(gl_mask.size(), cpu_mask.size());
    ASSERT_GT(cpu.CountPixels(), 5000u);
    const double iou = MaskIoU(gl_mask, cpu_mask);
    EXPECT_GE(iou, 0.99) << "pose t=" << pose.translation.transpose();
    // Per structure: the GL colour identifies the structure; compare with the CPU structure ids.
    const std::vector<uint8_t> rgba = renderer.ReadRgba();
    for (int s = 0; s < 3; ++s) {
      std::vector<uint8_t> gl_s(cpu_mask.size()), cpu_s = cpu.Mask(s);
      const Eigen::Vector3f c = twin.structures[s].color * 255.f;
      for (size_t i = 0; i < gl_s.size(); ++i) {
        const bool match = rgba[4 * i + 3] > 0 && std::abs(rgba[4 * i] - c.x()) < 2 &&
                           std::abs(rgba[4 * i + 1] - c.y()) < 2 && std::abs(rgba[4 * i + 2] - c.z()) < 2;
        gl_s[i] = match ? 255 : 0;
      }
      if (cpu.CountPixels(s) > 500) EXPECT_GE(MaskIoU(gl_s, cpu_s), 0.97) << "structure " << s;
    }
  }
}

TEST_F(TwinRendererTest, ModesAndVisibility) {
  const PatientTwin twin = TwoPartTwin();
  TwinRenderer renderer;
  renderer.SetTwin(twin);
  const CameraModel cam =
      *CameraModel::FromK((Eigen::Matrix3d() << 500, 0, 159.5, 0, 500, 119.5, 0, 0, 1).finished(), 320, 240);
  const Rigid3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 400));
  auto count = [](const std::vector<uint8_t>& m) {
    size_t n = 0;
    for (uint8_t v : m) n += v != 0;
    return n;
  };
  TwinRenderOptions solid;
  renderer.Render(cam, pose, solid);
  const size_t solid_px = count(renderer.ReadMask());
  TwinRenderOptions silhouette;
  silhouette.mode = RenderMode::kSilhouette;
  renderer.Render(cam, pose, silhouette);
  const size_t contour_px = count(renderer.ReadMask());
  EXPECT_GT(contour_px, 100u);
  EXPECT_LT(contour_px, solid_px / 2);
  TwinRenderOptions wire;
  wire.mode = RenderMode::kWireframe;
  renderer.Render(cam, pose, wire);
  const size_t wire_px = count(renderer.ReadMask());
  EXPECT_GT(wire_px, 100u);
  EXPECT_LT(wire_px, solid_px);
  // Hiding every structure leaves an empty image.
  TwinRenderOptions hidden;
  for (const auto& s : twin.structures) hidden.styles.push_back({s.color, s.opacity, false});
  renderer.Render(cam, pose, hidden);
  EXPECT_EQ(count(renderer.ReadMask()), 0u);
  // Transparent mode blends: a half-transparent parenchyma lets the image behind it show (alpha < 255).
  TwinRenderOptions transparent;
  transparent.mode = RenderMode::kTransparent;
  for (const auto& s : twin.structures) transparent.styles.push_back({s.color, 0.5f, true});
  renderer.Render(cam, pose, transparent);
  const std::vector<uint8_t> rgba = renderer.ReadRgba();
  const size_t center = (120 * 320 + 160) * 4;
  EXPECT_GT(rgba[center + 3], 100);
  EXPECT_LT(rgba[center + 3], 255);
}

TEST_F(TwinRendererTest, CoarseLevelOfDetailDrawsNearlyTheSameMaskWithATenthOfTheTriangles) {
  PatientTwin twin;
  TwinStructure fine;
  fine.name = "parenchyma";
  fine.role = StructureRole::kParenchyma;
  fine.mesh = MakeEllipsoid(Eigen::Vector3d(35, 55, 28), 75);  // 112,500 faces: over the 100k threshold
  twin.structures.push_back(fine);
  TwinStructure small;
  small.name = "tumour";
  small.mesh = MakeUvSphere(10, 24, 12);
  for (auto& p : small.mesh.positions) p += Eigen::Vector3f(20, 15, -25);
  twin.structures.push_back(small);
  TwinRenderer renderer;
  renderer.SetTwin(twin);
  EXPECT_EQ(renderer.NumTriangles(), twin.NumFaces());
  // The big structure drops to a tenth, but not under 20,000 triangles (here: 20,000); the small one is kept whole.
  EXPECT_LE(renderer.NumCoarseTriangles(), 20000 + small.mesh.faces.size());
  EXPECT_GE(renderer.NumCoarseTriangles(), 15000 + small.mesh.faces.size());
  const CameraModel cam =
      *CameraModel::FromK((Eigen::Matrix3d() << 700, 0, 319.5, 0, 700, 255.5, 0, 0, 1).finished(), 640, 512);
  const Rigid3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 0.3).normalized())),
                    Eigen::Vector3d(5, -3, 240));
  TwinRenderOptions options;
  options.flat = true;
  renderer.Render(cam, pose, options);
  const std::vector<uint8_t> full = renderer.ReadMask();
  const std::vector<uint8_t> full_rgba = renderer.ReadRgba();
  options.coarse = true;
  renderer.Render(cam, pose, options);
  const std::vector<uint8_t> coarse = renderer.ReadMask();
  EXPECT_GT(MaskIoU(full, coarse), 0.98);
  EXPECT_LT(MaskIoU(full, coarse), 1.0);  // it is another mesh
  options.coarse = false;
  renderer.Render(cam, pose, options);
  EXPECT_EQ(renderer.ReadRgba(), full_rgba);  // and the full one comes back exactly
}

}  // namespace
}  // namespace twinlabel::ui
