// The view presets and Fit twin driven through the workstation (every panel drawn on an offscreen GL context,
// keys fed to ImGui as the window does): Shift+1 turns the twin to its anterior view and fits it, Ctrl+Z gives the
// previous pose back, Num7 shows the superior view, Shift+F fits keeping the rotation.
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>
#include <imgui.h>
#include <stdlib.h>

#include <filesystem>
#include <initializer_list>

#include "tests/labelling/export_fixture.h"
#include "ui/gl_context.h"
#include "ui/panels.h"
#include "ui/twin_view.h"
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

}  // namespace
}  // namespace twinlabel::ui
