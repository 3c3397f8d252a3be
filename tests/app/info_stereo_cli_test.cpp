// End-to-end test of `twinlabel info PROJECT` on a stereo project (`synth --preset stereo` attaches the right view):
// each stereo sequence shows its right video, stereo calibration and baseline in the text and the --json output; a
// mono sequence shows none, and a stereo sequence whose right video went missing is still described, with the reason.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

class InfoStereoCli : public ::testing::Test {
 protected:
  testing::CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, scratch_.path()); }
  std::string File(const std::string& name) const { return scratch_.File(name); }
  testing::TestDir scratch_{"info_stereo"};
};

TEST_F(InfoStereoCli, ProjectShowsEachSequencesStereoView) {
  testing::CliResult r = Run("synth --out " + File("scene") + " --preset stereo --frames 3 --size 320x256 --seed 2 --keyframe-every 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string project = File("scene/project.twinlabel");

  r = Run("info " + project + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json doc = nlohmann::json::parse(r.out);
  ASSERT_EQ(doc["sequences"].size(), 1u);
  ASSERT_TRUE(doc["sequences"][0].contains("stereo")) << doc.dump(2);
  const nlohmann::json& st = doc["sequences"][0]["stereo"];
  EXPECT_EQ(st["layout"], "two-files");
  EXPECT_EQ(st["right_video_path"], "right.mp4");  // as stored: relative to the project's folder
  EXPECT_TRUE(fs::equivalent(st["right_video"].get<std::string>(), File("scene/right.mp4")));
  EXPECT_TRUE(fs::equivalent(st["calibration"].get<std::string>(), File("scene/calib.yaml")));
  EXPECT_NEAR(st["baseline_mm"].get<double>(), 4.5, 1e-6);  // the synthetic scene's baseline
  EXPECT_EQ(st["right_camera"]["width"], 320);
  EXPECT_EQ(st["right_camera"]["height"], 256);
  EXPECT_FALSE(st.contains("error"));

  // The text output carries the same.
  r = Run("info " + project);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("stereo:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("right_video_path: right.mp4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("baseline_mm: 4.5"), std::string::npos) << r.out;

  // A mono sequence on the same files: no stereo entry.
  r = Run("new " + File("mono.twinlabel") + " --video " + File("scene/video.mp4") + " --calib " +
          File("scene/calib.yaml") + " --twin " + File("scene/twin/twin.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("info " + File("mono.twinlabel") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  doc = nlohmann::json::parse(r.out);
  ASSERT_EQ(doc["sequences"].size(), 1u);
  EXPECT_FALSE(doc["sequences"][0].contains("stereo"));

  // The right video removed: info still describes the project and says what is wrong with the stereo view.
  fs::remove(File("scene/right.mp4"));
  r = Run("info " + project + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  doc = nlohmann::json::parse(r.out);
  const nlohmann::json& broken = doc["sequences"][0]["stereo"];
  EXPECT_EQ(broken["right_video_path"], "right.mp4");
  ASSERT_TRUE(broken.contains("error")) << broken.dump(2);
  EXPECT_NE(broken["error"].get<std::string>().find("right.mp4"), std::string::npos) << broken.dump(2);
  EXPECT_NEAR(broken["baseline_mm"].get<double>(), 4.5, 1e-6);  // the calibration is still there
}

}  // namespace
}  // namespace twinlabel
