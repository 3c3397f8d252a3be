// Bringing the twin into view (session/twin_view.h): the fit centres the projected box and makes it span half the image
// on several twins (a procedural kidney, and the real kidney, multi-structure liver and liver phantom of
// ../shared/data, in scanner coordinates far from the origin); presets look at the named face; the rotation speed
// follows the twin's size on screen; roll keeps the pivot.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "assets/synth_kidney.h"
#include "assets/twin_io.h"
#include "core/rasterizer.h"
#include "session/manipulation.h"
#include "session/twin_view.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
const fs::path kData = TWINLABEL_SHARED_DATA_DIR;

CameraModel Camera(int width, int height, double f) {
  return *CameraModel::FromK((Eigen::Matrix3d() << f, 0, 0.45 * width, 0, f, 0.55 * height, 0, 0, 1).finished(),
                             width, height);
}

Eigen::Quaterniond RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

// Fits at a few rotations and checks the projected box of every vertex of every structure.
void ExpectFits(const PatientTwin& twin, const CameraModel& cam) {
  std::mt19937 rng(7);
  const std::vector<Eigen::Vector3d> all = TwinViewPoints(twin, 1u << 30);
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE("rotation " + std::to_string(k));
    const Eigen::Quaterniond R = k == 0 ? Eigen::Quaterniond::Identity() : RandomRotation(rng);
    auto fit = FitTwin(twin, R, cam);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    EXPECT_TRUE(fit->cam_from_twin.rotation.isApprox(R));
    const ImageBox box = ProjectedBox(all, fit->cam_from_twin, cam);
    ASSERT_TRUE(box.valid);
    EXPECT_NEAR(box.Center().x(), (cam.width - 1) * 0.5, 2.0);
    EXPECT_NEAR(box.Center().y(), (cam.height - 1) * 0.5, 2.0);
    const double fill = std::max(box.Size().x() / cam.width, box.Size().y() / cam.height);
    EXPECT_NEAR(fill, 0.5, 0.02);
    EXPECT_GE(box.min.x(), 0.0);
    EXPECT_GE(box.min.y(), 0.0);
    EXPECT_LE(box.max.x(), cam.width - 1.0);
    EXPECT_LE(box.max.y(), cam.height - 1.0);
    // FitView (the Fit twin button) gives the same pose.
    const Rigid3 view = FitView(twin, Rigid3(R, Eigen::Vector3d(0, 0, 50)), cam, 0.5);
    EXPECT_LT((view.translation - fit->cam_from_twin.translation).norm(), 1e-6);
  }
}

PatientTwin LoadShared(const std::string& folder) {
  auto twin = LoadTwin((kData / folder).string());
  EXPECT_TRUE(twin.ok()) << twin.status().message();
  return twin.ok() ? *twin : PatientTwin();
}

TEST(TwinView, FitCentresAndSpansHalfTheImageOnAProceduralKidney) {
  ExpectFits(MakeSynthKidney().twin, Camera(640, 512, 600));
}

TEST(TwinView, FitOnTheRealKidneyLiverAndPhantom) {
  for (const char* folder : {"sks-kidney-models", "sks-liver-models", "bard-liver-phantom-models"}) {
    SCOPED_TRACE(folder);
    if (!fs::is_directory(kData / folder)) GTEST_SKIP() << "shared data folder " << (kData / folder) << " is absent";
    const PatientTwin twin = LoadShared(folder);
    ASSERT_FALSE(twin.structures.empty());
    ExpectFits(twin, Camera(1280, 720, 1100));
  }
}

// What a user sees: the twin rendered at the fitted pose (what the workstation shows on opening and after Fit twin)
// on the real multi-structure liver in a 1280x720 view with a 70-degree estimated camera: the whole twin lies
// inside the image, centred, at about half its width or height, and every structure rendered alone is inside too.
TEST(TwinView, FitPutsTheWholeLiverInTheRenderedImage) {
  if (!fs::is_directory(kData / "sks-liver-models")) GTEST_SKIP() << "shared data folder sks-liver-models is absent";
  const PatientTwin twin = LoadShared("sks-liver-models");
  ASSERT_GE(twin.structures.size(), 9u);
  const double f = 0.5 * 1280 / std::tan(0.5 * 70.0 * M_PI / 180.0);
  const CameraModel cam =
      *CameraModel::FromK((Eigen::Matrix3d() << f, 0, 639.5, 0, f, 359.5, 0, 0, 1).finished(), 1280, 720);
  const Rigid3 pose = FitView(twin, Rigid3(), cam, 0.5);
  auto bounds = [&](const RasterImage& image, int* x0, int* y0, int* x1, int* y1) {
    *x0 = image.width, *y0 = image.height, *x1 = -1, *y1 = -1;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x)
        if (image.Covered(x, y)) {
          *x0 = std::min(*x0, x), *x1 = std::max(*x1, x), *y0 = std::min(*y0, y), *y1 = std::max(*y1, y);
        }
  };
  int x0, y0, x1, y1;
  bounds(Rasterize(cam, pose, twin), &x0, &y0, &x1, &y1);
  ASSERT_GE(x1, 0) << "nothing rendered";
  EXPECT_GT(x0, 0);
  EXPECT_GT(y0, 0);
  EXPECT_LT(x1, cam.width - 1);
  EXPECT_LT(y1, cam.height - 1);
  EXPECT_NEAR(0.5 * (x0 + x1), 639.5, 4.0);
  EXPECT_NEAR(0.5 * (y0 + y1), 359.5, 4.0);
  EXPECT_NEAR(std::max((x1 - x0 + 1.0) / cam.width, (y1 - y0 + 1.0) / cam.height), 0.5, 0.02);
  for (size_t i = 0; i < twin.structures.size(); ++i) {
    SCOPED_TRACE(twin.structures[i].name);
    RasterOptions one;
    one.structures = {static_cast<int>(i)};
    int a0, b0, a1, b1;
    bounds(Rasterize(cam, pose, twin, one), &a0, &b0, &a1, &b1);
    EXPECT_GE(a1, 0) << "structure not in the image";
    EXPECT_GE(a0, x0);
    EXPECT_LE(a1, x1);
  }
}

TEST(TwinView, FitFollowsVisibilityAndRejectsAnEmptyTwin) {
  PatientTwin twin = MakeSynthKidney().twin;
  const CameraModel cam = Camera(640, 512, 600);
  auto whole = FitTwin(twin, Eigen::Quaterniond::Identity(), cam);
  for (size_t i = 1; i < twin.structures.size(); ++i) twin.structures[i].visible = false;
  auto parenchyma = FitTwin(twin, Eigen::Quaterniond::Identity(), cam);
  ASSERT_TRUE(whole.ok() && parenchyma.ok());
  // Hiding the vessels leaving the hilum shrinks the box, so the fit comes closer.
  EXPECT_LT(parenchyma->cam_from_twin.translation.z(), whole->cam_from_twin.translation.z() - 1.0);
  EXPECT_FALSE(FitTwin(PatientTwin(), Eigen::Quaterniond::Identity(), cam).ok());
}

TEST(TwinView, PresetsFromThePrototypeFrameLookAtTheNamedFace) {
  PatientTwin twin = MakeSynthKidney().twin;  // prototype frame: superior +x, lateral +y, anterior -z
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  twin.prototype_from_twin = Rigid3(turn, Eigen::Vector3d(5, -3, 2));
  auto frame = ComputeTwinViewFrame(twin);
  ASSERT_TRUE(frame.ok()) << frame.status().message();
  EXPECT_TRUE(frame->anatomical);
  // In the twin frame the anatomical directions are the prototype's turned back.
  EXPECT_TRUE(frame->superior.isApprox(turn.conjugate() * Eigen::Vector3d::UnitX(), 1e-9));
  struct Case { ViewPreset preset; Eigen::Vector3d view_in_prototype, up_in_prototype; };
  const Case cases[] = {
      {ViewPreset::kAnterior, {0, 0, 1}, {1, 0, 0}},  {ViewPreset::kPosterior, {0, 0, -1}, {1, 0, 0}},
      {ViewPreset::kLateral, {0, -1, 0}, {1, 0, 0}},  {ViewPreset::kMedial, {0, 1, 0}, {1, 0, 0}},
      {ViewPreset::kSuperior, {-1, 0, 0}, {0, 0, -1}}, {ViewPreset::kInferior, {1, 0, 0}, {0, 0, -1}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(ViewPresetName(c.preset));
    const Eigen::Quaterniond cam_from_twin = PresetRotation(*frame, c.preset);
    const Eigen::Quaterniond cam_from_prototype = cam_from_twin * turn.conjugate();
    // Camera +z (viewing direction) and -y (image up) in the prototype frame.
    EXPECT_TRUE((cam_from_prototype.conjugate() * Eigen::Vector3d::UnitZ()).isApprox(c.view_in_prototype, 1e-9));
    EXPECT_TRUE((cam_from_prototype.conjugate() * -Eigen::Vector3d::UnitY()).isApprox(c.up_in_prototype, 1e-9));
  }
  // The anterior view shows the parenchyma's anterior face (prototype -z), the posterior view its posterior face.
  twin.prototype_from_twin = Rigid3::Identity();
  for (size_t i = 1; i < twin.structures.size(); ++i) twin.structures[i].visible = false;
  frame = ComputeTwinViewFrame(twin);
  ASSERT_TRUE(frame.ok());
  const CameraModel cam = Camera(640, 512, 600);
  auto fit = FitTwin(twin, PresetRotation(*frame, ViewPreset::kAnterior), cam);
  ASSERT_TRUE(fit.ok());
  auto hit = PickTwin(twin, fit->cam_from_twin, cam, Eigen::Vector2d(319.5, 255.5));
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->structure, 0);
  EXPECT_LT(hit->point_in_twin.z(), -5.0);
  fit = FitTwin(twin, PresetRotation(*frame, ViewPreset::kPosterior), cam);
  ASSERT_TRUE(fit.ok());
  hit = PickTwin(twin, fit->cam_from_twin, cam, Eigen::Vector2d(319.5, 255.5));
  ASSERT_TRUE(hit.has_value());
  EXPECT_GT(hit->point_in_twin.z(), 5.0);
}

TEST(TwinView, PresetsFallBackToPrincipalAxesAndSaySo) {
  PatientTwin twin = MakeSynthKidney().twin;
  twin.prototype_from_twin.reset();
  auto frame = ComputeTwinViewFrame(twin);
  ASSERT_TRUE(frame.ok()) << frame.status().message();
  EXPECT_FALSE(frame->anatomical);
  EXPECT_NE(frame->source.find("principal axes"), std::string::npos);
  // The kidney's long axis is the twin's x: "superior" is +-x, and the frame is right-handed like the prototype's.
  EXPECT_GT(std::abs(frame->superior.x()), 0.95);
  EXPECT_NEAR(frame->superior.cross(frame->lateral).dot(-frame->anterior), 1.0, 1e-9);
  for (int p = 0; p < kNumViewPresets; ++p) {
    const Eigen::Quaterniond q = PresetRotation(*frame, static_cast<ViewPreset>(p));
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_NEAR(q.toRotationMatrix().determinant(), 1.0, 1e-9);
  }
  PatientTwin line;
  TwinStructure st;
  for (int i = 0; i < 10; ++i) st.mesh.positions.emplace_back(static_cast<float>(i), 0.f, 0.f);
  line.structures.push_back(st);
  EXPECT_FALSE(ComputeTwinViewFrame(line).ok());
}

TEST(TwinView, RotationSpeedTurnsHalfATurnAcrossTheTwin) {
  // A drag across the twin's screen diameter turns 180 degrees, whatever its size on screen.
  for (double diameter : {120.0, 400.0, 900.0}) {
    const double rad_per_px = RotationDegreesPerPixel(diameter) * M_PI / 180.0;
    const Eigen::Quaterniond q = DragRotation(Eigen::Vector2d(diameter, 0), rad_per_px);
    EXPECT_NEAR(Eigen::AngleAxisd(q).angle(), M_PI, 1e-9);
  }
  EXPECT_DOUBLE_EQ(RotationDegreesPerPixel(10.0), 3.0);  // clamped at 60 px
  // Dragging right turns the front surface (towards the camera, -z) to the right (+x); dragging down, down.
  const Eigen::Vector3d front(0, 0, -1);
  EXPECT_GT((DragRotation(Eigen::Vector2d(30, 0), 0.01) * front).x(), 0.2);
  EXPECT_GT((DragRotation(Eigen::Vector2d(0, 30), 0.01) * front).y(), 0.2);
  EXPECT_TRUE(DragRotation(Eigen::Vector2d::Zero(), 0.01).isApprox(Eigen::Quaterniond::Identity()));
}

TEST(TwinView, RollFollowsTheCursorAroundThePivot) {
  const CameraModel cam = Camera(640, 512, 600);
  const Rigid3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())), Eigen::Vector3d(30, -20, 300));
  const Eigen::Vector3d pivot(10, 5, -8);
  const Eigen::Vector2d c = cam.ProjectPinhole(pose * pivot);
  // A quarter turn of the cursor around the pivot's pixel, clockwise on screen.
  const double angle = RollAngle(c, c + Eigen::Vector2d(50, 0), c + Eigen::Vector2d(0, 50), 0.01);
  EXPECT_NEAR(angle, M_PI / 2, 1e-12);
  const Rigid3 rolled = RollAboutPivot(pose, angle, pivot);
  EXPECT_LT(((rolled * pivot) - (pose * pivot)).norm(), 1e-9);  // the pivot stays put
  // A twin point right of the pivot on screen ends up below it.
  const Eigen::Vector3d right_in_cam = pose * pivot + Eigen::Vector3d(20, 0, 0);
  const Eigen::Vector3d right_in_twin = pose.Inverse() * right_in_cam;
  const Eigen::Vector2d moved = cam.ProjectPinhole(rolled * right_in_twin) - c;
  EXPECT_GT(moved.y(), 15.0);
  EXPECT_LT(std::abs(moved.x()), 5.0);
  // Near the pivot the horizontal motion drives the roll.
  EXPECT_NEAR(RollAngle(c, c + Eigen::Vector2d(2, 0), c + Eigen::Vector2d(12, 3), 0.01), 0.1, 1e-12);
}

}  // namespace
}  // namespace twinlabel
