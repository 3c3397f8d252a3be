// The workstation's layout at 1280x720 and 1600x1000, drawn for real (every panel, on an offscreen GL context, no
// window): in every section no tab label is clipped, even when the side panel was dragged narrow; the status bar
// lies inside the window with its text inside it; the film strip lies inside the bottom pane; a registration's
// proposal bar lies under the image, never over it. The layout settings survive a round trip through their file.
#include <gtest/gtest.h>
#include <imgui.h>
#include <stdlib.h>

#include <filesystem>

#include "tests/labelling/export_fixture.h"
#include "ui/gl_context.h"
#include "ui/layout_settings.h"
#include "ui/panels.h"
#include "ui/workstation_layout.h"

namespace twinlabel::ui {
namespace {

namespace fs = std::filesystem;

// An ImGui context of a given display size with its font atlas built (nothing is rendered).
class ImGuiFrames {
 public:
  ImGuiFrames(float width, float height) : context_(ImGui::CreateContext()) {
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.DisplaySize = ImVec2(width, height);
    io.DeltaTime = 1.0f / 60.0f;
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);
    ImGui::StyleColorsDark();
  }
  ~ImGuiFrames() { ImGui::DestroyContext(context_); }
  void Draw(AppState& app, int frames) {
    for (int i = 0; i < frames; ++i) {
      ImGui::NewFrame();
      DrawWorkstationFrame(app);
      ImGui::Render();
    }
  }

 private:
  ImGuiContext* context_;
};

class WorkstationLayout : public ::testing::Test {
 protected:
  void SetUp() override {
    auto gl = OffscreenGlContext::Create();
    if (!gl.ok()) GTEST_SKIP() << "no offscreen OpenGL: " << gl.status().message();
    gl_ = std::move(gl).value();
    config_ = fs::temp_directory_path() / ("twinlabel_layout_config_" + std::to_string(::getpid()));
    fs::remove_all(config_);
    ::setenv("XDG_CONFIG_HOME", config_.c_str(), 1);  // the recent-projects and layout files go here
    testing::SynthProject p = testing::MakeSynthProject("ui_layout", 24, 640, 512, 6);
    project_ = p.store->path();
  }
  void TearDown() override {
    ::unsetenv("XDG_CONFIG_HOME");
    if (!config_.empty()) fs::remove_all(config_);
  }

  // Draws every section at a window size and checks what the layout measured.
  void CheckEverySection(float width, float height) {
    ImGuiFrames imgui(width, height);
    AppState app;
    app.renderer = std::make_unique<TwinRenderer>();
    OpenProject(app, project_);
    ASSERT_NE(app.session, nullptr) << app.open_error;
    app.layout.left_width = 120;  // dragged narrower than the tabs need: the layout must widen it
    for (int g = 0; g < kNumPanelGroups; ++g) {
      SCOPED_TRACE(std::string("section ") + PanelGroupLabel(static_cast<PanelGroup>(g)) + " at " +
                   std::to_string(static_cast<int>(width)) + "x" + std::to_string(static_cast<int>(height)));
      app.layout.group = static_cast<PanelGroup>(g);
      app.layout.Select();
      imgui.Draw(app, 5);
      const LayoutReport& r = app.layout_report;
      EXPECT_EQ(app.layout.group, static_cast<PanelGroup>(g));  // the chosen section is the one shown
      // Sections, the bottom pane's two tabs, and the section's own tabs.
      const size_t own = g == 0 ? kNumAlignTabs : (g == 2 ? kNumReviewTabs : (g == 3 ? kNumProjectTabs : 0));
      EXPECT_EQ(r.tabs.size(), kNumPanelGroups + 2 + own);
      for (const LayoutReport::Tab& tab : r.tabs)
        EXPECT_FALSE(tab.Clipped()) << tab.label << ": " << tab.tab_width << " px for " << tab.label_width;
      EXPECT_GT(r.status_bar.height(), 0);
      EXPECT_TRUE(r.window.Contains(r.status_bar))
          << "status bar y " << r.status_bar.y0 << "-" << r.status_bar.y1 << ", window to " << r.window.y1;
      EXPECT_GT(r.status_text.height(), 0);
      EXPECT_TRUE(r.status_bar.Contains(r.status_text))
          << "status text y " << r.status_text.y0 << "-" << r.status_text.y1 << " in " << r.status_bar.y0 << "-"
          << r.status_bar.y1;
      EXPECT_GE(r.film_strip.height(), 40);
      EXPECT_TRUE(r.bottom_pane.Contains(r.film_strip))
          << "film strip to y " << r.film_strip.y1 << ", pane to " << r.bottom_pane.y1;
      // The image gets most of the window's height.
      EXPECT_GE(r.canvas.height(), 0.55f * height);
      EXPECT_TRUE(r.canvas.Contains(r.image, 1.0f));
    }
  }

  std::unique_ptr<OffscreenGlContext> gl_;
  fs::path config_;
  std::string project_;
};

TEST_F(WorkstationLayout, EverySectionFitsAt1280x720) { CheckEverySection(1280, 720); }

TEST_F(WorkstationLayout, EverySectionFitsAt1600x1000) { CheckEverySection(1600, 1000); }

TEST_F(WorkstationLayout, TheProposalBarLiesUnderTheImageNotOverIt) {
  ImGuiFrames imgui(1280, 720);
  AppState app;
  app.renderer = std::make_unique<TwinRenderer>();
  OpenProject(app, project_);
  ASSERT_NE(app.session, nullptr) << app.open_error;
  app.session->SetFrame(3);
  imgui.Draw(app, 3);
  const float canvas_without = app.layout_report.canvas.height();
  EXPECT_EQ(app.layout_report.preview_bar.height(), 0);
  ShowPosePreview(app.preview, *app.session, app.session->pose(), "contour snap", PoseSource::kManual,
                  "edge RMS 3.10 -> 1.20 px, 40 of 179 points matched, not converged\nrotation +-2.0 deg",
                  "did not converge, matched only 40 of 179 points (under half)");
  imgui.Draw(app, 3);
  const LayoutReport& r = app.layout_report;
  ASSERT_GT(r.preview_bar.height(), 0);
  EXPECT_FALSE(r.canvas.Overlaps(r.preview_bar));
  EXPECT_FALSE(r.image.Overlaps(r.preview_bar));
  EXPECT_GE(r.preview_bar.y0, r.canvas.y1);
  EXPECT_LT(r.canvas.height(), canvas_without);
  EXPECT_TRUE(r.canvas.Contains(r.image, 1.0f));  // refitted into the smaller canvas
}

TEST_F(WorkstationLayout, SettingsSurviveTheirFile) {
  LayoutState l;
  l.left_width = 412;
  l.bottom_height = 260;
  l.group = PanelGroup::kReview;
  l.align_tab = AlignTab::kRegister;
  l.project_tab = ProjectTab::kHistory;
  l.bottom_tab = BottomTab::kPlots;
  l.show_film_strip = false;
  ASSERT_TRUE(SaveLayoutSettings(l).ok());
  EXPECT_TRUE(fs::exists(config_ / "twinlabel" / "layout.ini"));
  LayoutState back;
  back.select_frames = 0;
  LoadLayoutSettings(back);
  EXPECT_FLOAT_EQ(back.left_width, 412);
  EXPECT_FLOAT_EQ(back.bottom_height, 260);
  EXPECT_EQ(back.group, PanelGroup::kReview);
  EXPECT_EQ(back.align_tab, AlignTab::kRegister);
  EXPECT_EQ(back.project_tab, ProjectTab::kHistory);
  EXPECT_EQ(back.bottom_tab, BottomTab::kPlots);
  EXPECT_FALSE(back.show_film_strip);
  EXPECT_TRUE(back.show_plots);
  EXPECT_GT(back.select_frames, 0);  // the loaded tabs are selected at the next draw
  // Garbage and out-of-range values keep the defaults.
  LayoutState junk;
  ParseLayoutSettings("left_width = wide\ngroup = 7\nbottom_tab=1\nnonsense\nleft_width = -3\n", junk);
  EXPECT_FLOAT_EQ(junk.left_width, LayoutState().left_width);
  EXPECT_EQ(junk.group, LayoutState().group);
  EXPECT_EQ(junk.bottom_tab, BottomTab::kPlots);
}

// The section and widths a user chose come back when the workstation starts again (as RunWorkstation does: load
// the file, draw).
TEST_F(WorkstationLayout, TheChosenSectionIsShownAfterARestart) {
  LayoutState chosen;
  chosen.group = PanelGroup::kProject;
  chosen.project_tab = ProjectTab::kJobs;
  chosen.left_width = 400;
  ASSERT_TRUE(SaveLayoutSettings(chosen).ok());
  ImGuiFrames imgui(1280, 720);
  AppState app;
  app.renderer = std::make_unique<TwinRenderer>();
  LoadLayoutSettings(app.layout);
  OpenProject(app, project_);
  ASSERT_NE(app.session, nullptr) << app.open_error;
  imgui.Draw(app, 5);
  EXPECT_EQ(app.layout.group, PanelGroup::kProject);
  EXPECT_EQ(app.layout.project_tab, ProjectTab::kJobs);
  EXPECT_FLOAT_EQ(app.layout.left_width, 400);
}

}  // namespace
}  // namespace twinlabel::ui
