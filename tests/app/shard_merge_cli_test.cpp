// Shard outputs that merge (issue 23): `track --shard K/N --out-poses FILE` writes its own file and leaves the project
// untouched; `poses merge` writes the files in one transaction, making the same project as a single-process run, and
// refuses a truncated file, one from another project, or one made from other keyframes or settings.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "labelling/project_store.h"
#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;

class ShardMerge : public ::testing::Test {
 protected:
  void SetUp() override {
    const CliResult synth = Run("synth --out '" + scratch_.File("scene") +
                                "' --frames 48 --size 256x192 --keyframe-every 12 --seed 5");
    ASSERT_EQ(synth.code, 0) << synth.err;
    single_ = scratch_.File("scene/project.twinlabel");
    // A copy of the project file is the same project (as on a cluster node); the paths inside are relative.
    merged_ = scratch_.File("scene/merged.twinlabel");
    fs::copy_file(single_, merged_);
  }
  CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, scratch_.path()); }
  std::string Shard(int k, int n) const {
    return scratch_.File("shard_" + std::to_string(k) + "_of_" + std::to_string(n) + ".json");
  }
  void MakeShards(const std::string& project, int n) {
    for (int k = 1; k <= n; ++k) {
      const CliResult r = Run("track '" + project + "' --shard " + std::to_string(k) + "/" + std::to_string(n) +
                              " --out-poses '" + Shard(k, n) + "' --json");
      ASSERT_EQ(r.code, 0) << r.err;
    }
  }
  std::string Export(const std::string& project) {
    const std::string out = project + ".poses.json";
    const CliResult r = Run("poses export '" + project + "' --out '" + out + "'");
    EXPECT_EQ(r.code, 0) << r.err;
    return testing::SlurpFile(out);
  }
  static int64_t LastAudit(const std::string& project) {
    auto store = ProjectStore::Open(project, OpenMode::kReadOnly);
    EXPECT_TRUE(store.ok()) << store.status().message();
    return store.ok() ? (*store)->LastAuditId().value() : -1;
  }

  testing::TestDir scratch_{"shard_merge"};
  std::string single_, merged_;
};

TEST_F(ShardMerge, MergedShardsEqualASingleProcessRunAndASecondMergeChangesNothing) {
  const CliResult single = Run("track '" + single_ + "' --json");
  ASSERT_EQ(single.code, 0) << single.err;
  ASSERT_GT(nlohmann::json::parse(single.out)["frames_written"].get<int64_t>(), 30);
  const int tasks = nlohmann::json::parse(single.out)["tasks"];
  ASSERT_GE(tasks, 4);

  const int64_t before = LastAudit(merged_);
  MakeShards(merged_, 3);
  EXPECT_EQ(LastAudit(merged_), before) << "a shard writing its own file must not write the project";

  const std::string files = "'" + Shard(1, 3) + "' '" + Shard(2, 3) + "' '" + Shard(3, 3) + "'";
  const CliResult merge = Run("poses merge '" + merged_ + "' " + files + " --json");
  ASSERT_EQ(merge.code, 0) << merge.err;
  const nlohmann::json doc = nlohmann::json::parse(merge.out);
  EXPECT_EQ(doc["tasks_written"], tasks);
  EXPECT_EQ(doc["tasks_missing"], 0);

  // Byte for byte the same pose content, and the same stored rows (quaternions, every quality figure, gaps,
  // arrivals), as the single-process run.
  const std::string exported = Export(merged_);
  ASSERT_FALSE(exported.empty());
  EXPECT_EQ(exported, Export(single_));
  {
    auto a = ProjectStore::Open(single_, OpenMode::kReadOnly);
    auto b = ProjectStore::Open(merged_, OpenMode::kReadOnly);
    ASSERT_TRUE(a.ok() && b.ok());
    auto pa = (*a)->ReadFramePoses(1), pb = (*b)->ReadFramePoses(1);
    ASSERT_TRUE(pa.ok() && pb.ok());
    ASSERT_EQ(pa->size(), pb->size());
    for (size_t i = 0; i < pa->size(); ++i) {
      const FramePose &x = (*pa)[i], &y = (*pb)[i];
      EXPECT_EQ(x.frame, y.frame);
      EXPECT_TRUE(x.cam_from_twin.rotation.coeffs() == y.cam_from_twin.rotation.coeffs()) << "frame " << x.frame;
      EXPECT_TRUE(x.cam_from_twin.translation == y.cam_from_twin.translation) << "frame " << x.frame;
      EXPECT_EQ(x.source, y.source);
      EXPECT_EQ(x.quality.inliers, y.quality.inliers);
      for (auto [u, v] : {std::pair{x.quality.confidence, y.quality.confidence},
                          {x.quality.disagreement_mm, y.quality.disagreement_mm},
                          {x.quality.reprojection_px, y.quality.reprojection_px},
                          {x.quality.inlier_ratio, y.quality.inlier_ratio},
                          {x.quality.visible_fraction, y.quality.visible_fraction}})
        EXPECT_TRUE(u == v || (std::isnan(u) && std::isnan(v))) << "frame " << x.frame;
      EXPECT_EQ(x.quality.reacquired, y.quality.reacquired);
    }
    auto aa = (*a)->ReadTrackArrivals(1), ab = (*b)->ReadTrackArrivals(1);
    ASSERT_TRUE(aa.ok() && ab.ok());
    ASSERT_EQ(aa->size(), ab->size());
    for (size_t i = 0; i < aa->size(); ++i) EXPECT_EQ((*aa)[i].residual_mm, (*ab)[i].residual_mm);
  }

  // Merging the same files again writes nothing, and tracking afterwards finds every task up to date.
  const int64_t merged_audit = LastAudit(merged_);
  const CliResult again = Run("poses merge '" + merged_ + "' " + files + " --json");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(again.out)["tasks_written"], 0);
  EXPECT_EQ(nlohmann::json::parse(again.out)["tasks_up_to_date"], tasks);
  EXPECT_EQ(LastAudit(merged_), merged_audit);
  EXPECT_EQ(Export(merged_), exported);
  const CliResult retrack = Run("track '" + merged_ + "' --json");
  ASSERT_EQ(retrack.code, 0) << retrack.err;
  EXPECT_EQ(nlohmann::json::parse(retrack.out)["tasks_up_to_date"], tasks);
}

TEST_F(ShardMerge, BadShardFilesAreRefusedByNameAndNothingIsWritten) {
  MakeShards(merged_, 2);
  const int64_t before = LastAudit(merged_);
  auto refused = [&](const std::string& file, const std::string& why, const std::string& extra = "") {
    const CliResult r = Run("poses merge '" + merged_ + "' '" + Shard(1, 2) + "' '" + file + "'" + extra);
    EXPECT_EQ(r.code, 1) << file;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(why), std::string::npos) << r.err;
    EXPECT_EQ(LastAudit(merged_), before) << "a refused merge writes nothing, not even the good file";
  };
  // Truncated (a copy cut short).
  const std::string whole = testing::SlurpFile(Shard(2, 2));
  const std::string cut = scratch_.File("cut.json");
  std::ofstream(cut) << whole.substr(0, whole.size() / 2);
  refused(cut, "truncated");
  // Other tracking settings (a shard made by a build with other defaults).
  nlohmann::json doc = nlohmann::json::parse(whole);
  std::string digest = doc["track_shard"]["settings_digest"];
  const size_t at = digest.find("tracker.klt_window_px=");
  ASSERT_NE(at, std::string::npos) << digest;
  digest.insert(at + std::string("tracker.klt_window_px=").size(), "9");
  doc["track_shard"]["settings_digest"] = digest;
  const std::string settings = scratch_.File("settings.json");
  std::ofstream(settings) << doc.dump(1);
  refused(settings, "other tracking settings");
  // Frames that do not add up (a frame removed by hand).
  doc = nlohmann::json::parse(whole);
  doc["frames"].erase(doc["frames"].begin());
  const std::string damaged = scratch_.File("damaged.json");
  std::ofstream(damaged) << doc.dump(1);
  refused(damaged, "damaged or incomplete");
  // Another project, even one made from the same kind of scene.
  const CliResult other = Run("synth --out '" + scratch_.File("other") +
                              "' --frames 48 --size 256x192 --keyframe-every 12 --seed 5");
  ASSERT_EQ(other.code, 0) << other.err;
  const std::string foreign = scratch_.File("foreign.json");
  ASSERT_EQ(Run("track '" + scratch_.File("other/project.twinlabel") + "' --out-poses '" + foreign + "'").code, 0);
  refused(foreign, "another project");
  // A plain pose export is not a shard file.
  const std::string plain = scratch_.File("plain.json");
  ASSERT_EQ(Run("poses export '" + merged_ + "' --out '" + plain + "'").code, 0);
  refused(plain, "not the output of");

  // Keyframes edited after the shards were made: both files are now refused.
  const std::string keys = scratch_.File("keys.json");
  ASSERT_EQ(Run("poses export '" + merged_ + "' --out '" + keys + "' --which keyframes").code, 0);
  nlohmann::json key_doc = nlohmann::json::parse(testing::SlurpFile(keys));
  key_doc["frames"][1]["t"][0] = key_doc["frames"][1]["t"][0].get<double>() + 0.5;
  std::ofstream(keys) << key_doc.dump(1);
  ASSERT_EQ(Run("keyframes import '" + merged_ + "' --poses '" + keys + "' --frames 12").code, 0);
  const CliResult stale = Run("poses merge '" + merged_ + "' '" + Shard(2, 2) + "'");
  EXPECT_EQ(stale.code, 1);
  EXPECT_NE(stale.err.find(Shard(2, 2)), std::string::npos) << stale.err;
  EXPECT_NE(stale.err.find("keyframe 12 was edited"), std::string::npos) << stale.err;
}

TEST_F(ShardMerge, ShardsOfAFrameRangeMergeIntoWhatASingleRangedRunWrites) {
  // Frames 10-30 cut the tasks 0-12 and 24-36 (keyframes every 12 frames): those are tracked in full but store only
  // their frames in the range, and keep no signature.
  const CliResult single = Run("track '" + single_ + "' --from 10 --to 30 --json");
  ASSERT_EQ(single.code, 0) << single.err;
  for (int k = 1; k <= 2; ++k) {
    const CliResult r = Run("track '" + merged_ + "' --from 10 --to 30 --shard " + std::to_string(k) +
                            "/2 --out-poses '" + Shard(k, 2) + "' --json");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const nlohmann::json file = nlohmann::json::parse(testing::SlurpFile(Shard(1, 2)));
  EXPECT_EQ(file["track_shard"]["range"]["from"], 10);
  EXPECT_EQ(file["track_shard"]["range"]["to"], 30);
  for (const auto& f : file["frames"]) {
    EXPECT_GE(f["index"].get<int>(), 10);
    EXPECT_LE(f["index"].get<int>(), 30);
  }
  const std::string files = "'" + Shard(1, 2) + "' '" + Shard(2, 2) + "'";
  const CliResult merge = Run("poses merge '" + merged_ + "' " + files + " --json");
  ASSERT_EQ(merge.code, 0) << merge.err;
  EXPECT_EQ(nlohmann::json::parse(merge.out)["frames_written"],
            nlohmann::json::parse(single.out)["frames_written"]);
  const std::string tracked = scratch_.File("tracked.json");
  ASSERT_EQ(Run("poses export '" + merged_ + "' --which tracked --out '" + tracked + "'").code, 0);
  const nlohmann::json tracked_doc = nlohmann::json::parse(testing::SlurpFile(tracked));  // alive over the loop
  for (const auto& f : tracked_doc["frames"]) {
    EXPECT_GE(f["index"].get<int>(), 10);
    EXPECT_LE(f["index"].get<int>(), 30);
  }
  const std::string exported = Export(merged_);
  EXPECT_EQ(exported, Export(single_));
  // Parts of tasks keep no signature, but what they would write is there already: a second merge writes nothing.
  const int64_t audit = LastAudit(merged_);
  const CliResult again = Run("poses merge '" + merged_ + "' " + files + " --json");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(again.out)["tasks_written"], 0);
  EXPECT_EQ(LastAudit(merged_), audit);
  EXPECT_EQ(Export(merged_), exported);
}

}  // namespace
}  // namespace twinlabel
