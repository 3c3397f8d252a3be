// twinlabel render: see-through overlay by default, per-structure --opacity, the old multiplier still accepted.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "assets/video_source.h"
#include "tests/app/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

TEST(RenderCli, SeeThroughOpacitiesAndUsageErrors) {
  twinlabel::testing::TestDir scratch("render_cli");
  auto run = [&scratch](const std::string& args) { return twinlabel::testing::RunTwinlabel(args, scratch.path()); };
  const std::string dir = scratch.File("scene");
  ASSERT_EQ(run("synth --out " + dir + " --frames 6 --size 192x160 --keyframe-every 3 --observed-contours").code, 0);
  const std::string project = (fs::path(dir) / "project.twinlabel").string();
  const std::string see = scratch.File("see.mp4"), depth = scratch.File("depth.mp4");
  const auto a = run("render " + project + " --out " + see + " --opacity tumour_exophytic=1,tumour_endophytic=1 --json");
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(nlohmann::json::parse(a.out)["frames_with_pose"], 2);
  const auto b = run("render " + project + " --out " + depth + " --depth-only --no-legend --opacity 1 --json");
  ASSERT_EQ(b.code, 0) << b.err;
  // The two renderings differ on a keyframe (hidden tumours, legend, observed contours).
  auto va = twinlabel::VideoSource::Open(see), vb = twinlabel::VideoSource::Open(depth);
  ASSERT_TRUE(va.ok() && vb.ok());
  auto fa = (*va)->Frame(3), fb = (*vb)->Frame(3);
  ASSERT_TRUE(fa.ok() && fb.ok());
  cv::Mat diff;
  cv::absdiff(*fa, *fb, diff);
  EXPECT_GT(cv::sum(diff)[0] + cv::sum(diff)[1] + cv::sum(diff)[2], 1000.0);
  EXPECT_EQ(run("render " + project + " --out " + see + " --opacity tumour_exophytic=2").code, 2);
  EXPECT_EQ(run("render " + project + " --out " + see + " --opacity lots").code, 2);
  const auto unknown = run("render " + project + " --out " + see + " --opacity spleen=0.5");
  EXPECT_EQ(unknown.code, 1);
  EXPECT_NE(unknown.err.find("spleen"), std::string::npos) << unknown.err;
}

}  // namespace
