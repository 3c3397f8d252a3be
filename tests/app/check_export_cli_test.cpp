// End-to-end test of `check` (frame-content detectors, --no-video) and `export` (what it leaves out and why).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/app/cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::testing::CliResult;

class CheckExportCli : public ::testing::Test {
 protected:
  CliResult Run(const std::string& args) const { return twinlabel::testing::RunTwinlabel(args, scratch_.path()); }
  twinlabel::testing::TestDir scratch_{"check_export_cli"};
};

TEST_F(CheckExportCli, CheckDecodesTheVideoUnlessToldNotToAndExportSaysWhatItLeftOut) {
  const std::string dir = scratch_.File("scene");
  ASSERT_EQ(Run("synth --out " + dir + " --preset smooth --frames 24 --size 160x128 --keyframe-every 12").code, 0);
  const std::string project = dir + "/project.twinlabel";

  // Export before any content check: a warning, and every frame without a pose accounted for.
  const CliResult before = Run("export " + project + " --format csv --out " + scratch_.File("csv0") + " --json");
  ASSERT_EQ(before.code, 0) << before.err;
  EXPECT_NE(before.err.find("never content-checked"), std::string::npos) << before.err;
  const nlohmann::json e0 = nlohmann::json::parse(before.out);
  EXPECT_EQ(e0["frames_written"], 2);  // keyframes 0 and 12
  EXPECT_EQ(e0["excluded_by_reason"]["no_pose"], 22);
  EXPECT_EQ(e0["excluded"]["sequences"][0]["ranges"].size(), 2u);
  EXPECT_TRUE(fs::exists(scratch_.File("csv0") + "/excluded.json"));

  // A clean synthetic video raises no frame-content flag; the summary reports the scan's speed.
  const CliResult check = Run("check " + project);
  ASSERT_EQ(check.code, 0) << check.err;
  EXPECT_NE(check.out.find("frames_per_second"), std::string::npos) << check.out;
  const CliResult listed = Run("check " + project + " --json");
  ASSERT_EQ(listed.code, 0) << listed.err;
  const nlohmann::json flags = nlohmann::json::parse(listed.out);
  ASSERT_TRUE(flags.is_array());
  for (const auto& f : flags) ADD_FAILURE() << f.dump();
  const CliResult no_video = Run("check " + project + " --no-video");
  ASSERT_EQ(no_video.code, 0) << no_video.err;
  EXPECT_NE(no_video.out.find("skipped"), std::string::npos) << no_video.out;

  const CliResult after = Run("export " + project + " --format csv --out " + scratch_.File("csv1") + " --json");
  ASSERT_EQ(after.code, 0) << after.err;
  EXPECT_EQ(after.err.find("never content-checked"), std::string::npos) << after.err;
  EXPECT_TRUE(nlohmann::json::parse(after.out)["excluded"]["sequences"][0]["content_checked"].get<bool>());

  // Usage errors.
  EXPECT_EQ(Run("export " + project + " --format csv --out " + scratch_.File("x") + " --min-confidence 2").code, 2);
  EXPECT_EQ(Run("check " + project + " --no-such-flag").code, 2);
}

}  // namespace
