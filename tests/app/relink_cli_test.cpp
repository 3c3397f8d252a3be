// `twinlabel relink` (issue 19, item 4): a moved video breaks the commands that open the sequence until it is
// relinked; the relink is stored in the project and every later command uses it. Bad input exits 1 or 2.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;

TEST(RelinkCli, MovedVideoIsRelinkedForEveryLaterCommand) {
  testing::TestDir dir("relink_cli");
  auto run = [&dir](const std::string& args) { return testing::RunTwinlabel(args, dir.path()); };
  const std::string scene = dir.File("scene");
  const CliResult synth = run("synth --out '" + scene + "' --frames 8 --size 96x64 --keyframe-every 4");
  ASSERT_EQ(synth.code, 0) << synth.err;
  const std::string project = scene + "/project.twinlabel";
  fs::create_directories(dir.path() / "moved");
  const std::string moved = dir.File("moved/clip.mp4");
  fs::rename(scene + "/video.mp4", moved);

  const std::string export_bop = "export '" + project + "' --format bop --out '" + dir.File("bop") + "'";
  const CliResult broken = run(export_bop);
  EXPECT_EQ(broken.code, 1);
  EXPECT_NE(broken.err.find("relink"), std::string::npos) << broken.err;

  EXPECT_EQ(run("relink '" + project + "'").code, 2);  // no target
  EXPECT_EQ(run("relink '" + project + "' --video '" + moved + "' --twin '" + moved + "'").code, 2);
  const CliResult missing = run("relink '" + project + "' --video '" + dir.File("nowhere.mp4") + "'");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("does not exist"), std::string::npos) << missing.err;

  const CliResult relinked = run("relink '" + project + "' --video '" + moved + "' --json");
  ASSERT_EQ(relinked.code, 0) << relinked.err;
  const nlohmann::json doc = nlohmann::json::parse(relinked.out);
  EXPECT_EQ(doc["relinked"], "video");
  EXPECT_EQ(doc["after"], moved);
  const CliResult exported = run(export_bop);
  EXPECT_EQ(exported.code, 0) << exported.err;
  EXPECT_TRUE(fs::exists(dir.path() / "bop/manifest.json"));
}

}  // namespace
}  // namespace twinlabel
