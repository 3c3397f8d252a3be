// The view presets and Fit twin driven through the workstation (every panel drawn on an offscreen GL context,
// keys fed to ImGui as the window does): Shift+1 turns the twin to its anterior view and fits it, Ctrl+Z gives the
// previous pose back, Num7 shows the superior view, Shift+F fits keeping the rotation. Mouse drags on the image
// rotate about the twin point under the press at the twin-size speed; Ctrl+drag rolls like a dial about the centroid.
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>
#include <imgui.h>
#include <stdlib.h>

#include <filesystem>
#include <cfloat>
#include <initializer_list>

#include "session/manipulation.h"
#include "session/twin_view.h"
#include "tests/labelling/export_fixture.h"
#include "ui/gl_context.h"
#include "ui/panels.h"
#include "ui/twin_view_actions.h"
#include "ui/workstation_layout.h"

namespace twinlabel::ui {
namespace {

namespace fs = std::filesystem;

class TwinViewGui : public ::testing::Test {
 protected:
  void SetUp() override {
    auto gl = OffscreenGlContext::Create();
    if (!gl.ok()) GTEST_SKIP() << "no offscreen OpenGL: " << gl.status().message();
    gl_ = std::move(gl).value();
    config_ = fs::temp_directory_path() / ("twinlabel_view_config_" + std::to_string(::getpid()));
    fs::remove_all(config_);
    ::setenv("XDG_CONFIG_HOME", config_.c_str(), 1);
    testing::SynthProject p = testing::MakeSynthProject("ui_twin_view", 8, 640, 512, 4);
    project_ = p.store->path();
    context_ = ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.DisplaySize = ImVec2(1280, 720);
    io.DeltaTime = 1.0f / 60.0f;
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);
    app_ = std::make_unique<AppState>();
    app_->renderer = std::make_unique<TwinRenderer>();
    OpenProject(*app_, project_);
    ASSERT_NE(app_->session, nullptr) << app_->open_error;
    Draw(2);
  }
  void TearDown() override {
    app_.reset();
    if (context_) ImGui::DestroyContext(context_);
    ::unsetenv("XDG_CONFIG_HOME");
    if (!config_.empty()) fs::remove_all(config_);
  }
  void Draw(int frames) {
    for (int i = 0; i < frames; ++i) {
      ImGui::NewFrame();
      DrawWorkstationFrame(*app_);
      ImGui::Render();
    }
  }
  // Holds the modifiers, presses the key for one frame, releases everything for one frame.
  void Press(int key, std::initializer_list<int> modifiers = {}) {
    ImGuiIO& io = ImGui::GetIO();
    for (int m : modifiers) {
      io.KeysDown[m] = true;
      io.KeyShift |= m == GLFW_KEY_LEFT_SHIFT;
      io.KeyCtrl |= m == GLFW_KEY_LEFT_CONTROL;
    }
    io.KeysDown[key] = true;
    Draw(1);
    io.KeysDown[key] = false;
    for (int m : modifiers) io.KeysDown[m] = false;
    io.KeyShift = io.KeyCtrl = false;
    Draw(1);
  }
  // Screen position of a pinhole pixel of the image, and back (the image rect the viewport measured).
  ImVec2 ScreenFromPixel(const Eigen::Vector2d& px) const {
    const LayoutRect& r = app_->layout_report.image;
    const double zoom = r.width() / app_->session->camera().width;
    return ImVec2(static_cast<float>(r.x0 + (px.x() + 0.5) * zoom), static_cast<float>(r.y0 + (px.y() + 0.5) * zoom));
  }
  Eigen::Vector2d PixelFromScreen(const ImVec2& p) const {
    const LayoutRect& r = app_->layout_report.image;
    const double zoom = r.width() / app_->session->camera().width;
    return Eigen::Vector2d((p.x - r.x0) / zoom - 0.5, (p.y - r.y0) / zoom - 0.5);
  }
  // A left drag from `from` by `delta` (screen pixels) in 8 frames, optionally with Ctrl held.
  void Drag(const ImVec2& from, const ImVec2& delta, bool ctrl) {
    ImGuiIO& io = ImGui::GetIO();
    io.KeyCtrl = ctrl;
    io.KeysDown[GLFW_KEY_LEFT_CONTROL] = ctrl;
    io.MousePos = from;
    Draw(1);
    io.MouseDown[0] = true;
    Draw(1);
    for (int i = 1; i <= 8; ++i) {
      io.MousePos = ImVec2(from.x + delta.x * i / 8.0f, from.y + delta.y * i / 8.0f);
      Draw(1);
    }
    io.MouseDown[0] = false;
    Draw(1);
    io.KeyCtrl = false;
    io.KeysDown[GLFW_KEY_LEFT_CONTROL] = false;
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
    Draw(1);
  }
  // The projected box of every vertex of the twin at the session's pose.
  ImageBox Box() const {
    const Session& s = *app_->session;
    return ProjectedBox(TwinViewPoints(*s.twin(), 1u << 30), s.pose(), s.camera().WithoutDistortion());
  }
  void ExpectFitted() const {
    const CameraModel cam = app_->session->camera().WithoutDistortion();
    const ImageBox box = Box();
    ASSERT_TRUE(box.valid);
    EXPECT_NEAR(box.Center().x(), (cam.width - 1) * 0.5, 2.0);
    EXPECT_NEAR(box.Center().y(), (cam.height - 1) * 0.5, 2.0);
    EXPECT_NEAR(std::max(box.Size().x() / cam.width, box.Size().y() / cam.height), 0.5, 0.02);
  }

  std::unique_ptr<OffscreenGlContext> gl_;
  ImGuiContext* context_ = nullptr;
  fs::path config_;
  std::string project_;
  std::unique_ptr<AppState> app_;
};

TEST_F(TwinViewGui, PresetKeysTurnAndFitTheTwinAsUndoableEdits) {
  Session& s = *app_->session;
  ASSERT_TRUE(s.has_pose());
  const TwinViewFrame* frame = CurrentViewFrame(*app_);
  ASSERT_NE(frame, nullptr);
  EXPECT_TRUE(frame->anatomical);  // the synthetic twin carries its prototype registration
  const Rigid3 before = s.pose();

  Press(GLFW_KEY_1, {GLFW_KEY_LEFT_SHIFT});
  EXPECT_TRUE(s.pose().rotation.isApprox(PresetRotation(*frame, ViewPreset::kAnterior), 1e-9));
  EXPECT_FALSE(s.pose().IsApprox(before, 1e-6, 1e-6));
  ExpectFitted();
  EXPECT_EQ(s.history().UndoLabel(), "view anterior");
  // Shift+1 toggles no structure.
  for (const TwinStructure& st : s.twin()->structures) EXPECT_TRUE(st.visible) << st.name;

  Press(GLFW_KEY_Z, {GLFW_KEY_LEFT_CONTROL});
  EXPECT_TRUE(s.pose().IsApprox(before, 1e-9, 1e-6));

  Press(GLFW_KEY_KP_7);
  EXPECT_TRUE(s.pose().rotation.isApprox(PresetRotation(*frame, ViewPreset::kSuperior), 1e-9));
  ExpectFitted();
  Press(GLFW_KEY_KP_7, {GLFW_KEY_LEFT_CONTROL});
  EXPECT_TRUE(s.pose().rotation.isApprox(PresetRotation(*frame, ViewPreset::kInferior), 1e-9));

  // Shift+F after a move: back to the centre at half the image, the rotation kept.
  const Rigid3 moved(s.pose().rotation, s.pose().translation + Eigen::Vector3d(40, -25, 300));
  ASSERT_TRUE(s.SetPose(moved, "test move").ok());
  Press(GLFW_KEY_F, {GLFW_KEY_LEFT_SHIFT});
  EXPECT_TRUE(s.pose().rotation.isApprox(moved.rotation, 1e-12));
  ExpectFitted();
  EXPECT_EQ(s.history().UndoLabel(), "fit twin");
}


TEST_F(TwinViewGui, DragsTurnAboutThePointUnderTheCursorAtTheTwinsSpeed) {
  Session& s = *app_->session;
  Press(GLFW_KEY_1, {GLFW_KEY_LEFT_SHIFT});  // a known, fitted start
  const CameraModel cam = s.camera().WithoutDistortion();
  // Press on the twin a little off its box centre, so that the pivot is not the centroid.
  const ImageBox box = Box();
  const Eigen::Vector2d press_px = box.Center() + Eigen::Vector2d(0.12 * box.Size().x(), 0.1 * box.Size().y());
  const ImVec2 press0 = ScreenFromPixel(press_px);
  const ImVec2 press(std::floor(press0.x), std::floor(press0.y));  // ImGui floors the mouse position
  const Eigen::Vector2d press_back = PixelFromScreen(press);
  const Rigid3 start = s.pose();
  const auto hit = PickTwin(*s.twin(), start, cam, press_back);
  ASSERT_TRUE(hit.has_value()) << "no twin under the press";
  const double diameter = box.Size().maxCoeff();
  const float zoom = app_->layout_report.image.width() / cam.width;

  // A drag of a third of the twin's screen diameter to the right turns it ~60 degrees about the grabbed point.
  Drag(press, ImVec2(static_cast<float>(diameter / 3.0 * zoom), 0.0f), false);
  EXPECT_EQ(s.history().UndoLabel(), "rotate twin");
  const Eigen::Vector2d pivot_before = cam.ProjectPinhole(start * hit->point_in_twin);
  EXPECT_LT((cam.ProjectPinhole(s.pose() * hit->point_in_twin) - pivot_before).norm(), 0.01);
  EXPECT_LT(((s.pose() * hit->point_in_twin) - (start * hit->point_in_twin)).norm(), 1e-3);  // mm
  const double turned = Eigen::AngleAxisd(s.pose().rotation * start.rotation.conjugate()).angle() * 180.0 / M_PI;
  EXPECT_NEAR(turned, 60.0, 3.0);
  // About the camera's y axis (a horizontal drag).
  const Eigen::AngleAxisd turn(s.pose().rotation * start.rotation.conjugate());
  EXPECT_GT(std::abs(turn.axis().y()), 0.99);

  // Ctrl+drag: a quarter turn of the cursor around the twin's centroid on screen rolls the twin a quarter turn
  // about the viewing ray through the centroid.
  Press(GLFW_KEY_1, {GLFW_KEY_LEFT_SHIFT});
  const Rigid3 before_roll = s.pose();
  const ImVec2 c = ScreenFromPixel(cam.ProjectPinhole(before_roll * s.twin_centroid()));
  const float r = 60.0f;
  ImGuiIO& io = ImGui::GetIO();
  io.KeyCtrl = true;
  io.KeysDown[GLFW_KEY_LEFT_CONTROL] = true;
  io.MousePos = ImVec2(c.x + r, c.y);
  Draw(1);
  io.MouseDown[0] = true;
  Draw(1);
  for (int i = 1; i <= 8; ++i) {
    const float a = static_cast<float>(M_PI / 2 * i / 8.0);
    io.MousePos = ImVec2(c.x + r * std::cos(a), c.y + r * std::sin(a));
    Draw(1);
  }
  io.MouseDown[0] = false;
  Draw(1);
  io.KeyCtrl = false;
  io.KeysDown[GLFW_KEY_LEFT_CONTROL] = false;
  Draw(1);
  EXPECT_EQ(s.history().UndoLabel(), "roll twin");
  const Eigen::AngleAxisd roll(s.pose().rotation * before_roll.rotation.conjugate());
  EXPECT_NEAR(roll.angle(), M_PI / 2, 0.03);
  // The axis is the viewing ray through the grabbed point (clockwise on screen: along the ray, away from the camera).
  const Eigen::Vector3d ray = (before_roll * s.twin_centroid()).normalized();
  EXPECT_GT(roll.axis().dot(ray), 0.999);
  EXPECT_LT(((s.pose() * s.twin_centroid()) - (before_roll * s.twin_centroid())).norm(), 1e-6);
}

}  // namespace
}  // namespace twinlabel::ui
