// Shard outputs of `register learned` (issue 23): `register learned --shard K/N --out-poses FILE` writes its part of
// the frames' predictions to its own file and leaves the project untouched; `poses merge` writes the files in one
// transaction, making the same project as a single `register learned --write` run, and refuses a truncated file, one
// from another project, one made with another model, or one made before the sequence's calibration changed.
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

const std::string kModel = std::string(TWINLABEL_SOURCE_DIR) + "/tools/train/model/pose_net.onnx";
const std::string kCard = std::string(TWINLABEL_SOURCE_DIR) + "/tools/train/model/pose_net.card.json";

class LearnedShard : public ::testing::Test {
 protected:
  void SetUp() override {
    const CliResult synth = Run("synth --out '" + scratch_.File("scene") +
                                "' --frames 13 --size 192x160 --keyframe-every 6 --seed 77 --threads 1");
    ASSERT_EQ(synth.code, 0) << synth.err;
    single_ = scratch_.File("scene/project.twinlabel");
    merged_ = scratch_.File("scene/merged.twinlabel");
    fs::copy_file(single_, merged_);
  }
  CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, scratch_.path()); }
  std::string Shard(int k, int n) const {
    return scratch_.File("learned_" + std::to_string(k) + "_of_" + std::to_string(n) + ".json");
  }
  // Predicts shard k/n of every second frame into Shard(k, n).
  CliResult MakeShard(const std::string& project, int k, int n, const std::string& extra = "") const {
    return Run("register learned '" + project + "' --model '" + kModel + "' --stride 2 --shard " +
               std::to_string(k) + "/" + std::to_string(n) + " --out-poses '" + Shard(k, n) + "' --json" + extra);
  }
  std::string Export(const std::string& project) const {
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

  testing::TestDir scratch_{"learned_shard"};
  std::string single_, merged_;
};

TEST_F(LearnedShard, MergedShardsEqualASingleRunAndASecondMergeChangesNothing) {
  const CliResult single =
      Run("register learned '" + single_ + "' --model '" + kModel + "' --stride 2 --write --json");
  ASSERT_EQ(single.code, 0) << single.err;
  ASSERT_EQ(nlohmann::json::parse(single.out)["count"], 7);  // frames 0, 2, ..., 12

  const int64_t before = LastAudit(merged_);
  std::vector<int64_t> counts;
  for (int k = 1; k <= 3; ++k) {
    const CliResult r = MakeShard(merged_, k, 3);
    ASSERT_EQ(r.code, 0) << r.err;
    counts.push_back(nlohmann::json::parse(r.out)["count"].get<int64_t>());
  }
  EXPECT_EQ(counts, (std::vector<int64_t>{3, 2, 2}));  // contiguous parts, the first one longer
  EXPECT_EQ(LastAudit(merged_), before) << "a shard writing its own file must not write the project";

  // The file is a pose track of registered_learned predictions with the model's identity.
  const nlohmann::json file = nlohmann::json::parse(testing::SlurpFile(Shard(2, 3)));
  ASSERT_EQ(file["frames"].size(), 2u);
  EXPECT_EQ(file["frames"][0]["index"], 6);
  EXPECT_EQ(file["frames"][0]["source"], "registered_learned");
  EXPECT_EQ(file["frames"][0]["q"].size(), 4u);
  EXPECT_TRUE(file["frames"][0]["learned"].contains("orthonormality"));
  EXPECT_EQ(file["learned_shard"]["model"]["digest"].get<std::string>().rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(file["learned_shard"]["run_frames"], 7);

  const std::string files = "'" + Shard(1, 3) + "' '" + Shard(2, 3) + "' '" + Shard(3, 3) + "'";
  const CliResult merge = Run("poses merge '" + merged_ + "' " + files + " --model '" + kModel + "' --json");
  ASSERT_EQ(merge.code, 0) << merge.err;
  const nlohmann::json doc = nlohmann::json::parse(merge.out);
  EXPECT_EQ(doc["frames_written"], 7);
  EXPECT_EQ(doc["learned_shards_missing"], 0);
  const std::string exported = Export(merged_);
  ASSERT_NE(exported.find("registered_learned"), std::string::npos);
  EXPECT_EQ(exported, Export(single_)) << "the merge must store what a single run stores, bit for bit";

  const int64_t merged_audit = LastAudit(merged_);
  const CliResult again = Run("poses merge '" + merged_ + "' " + files + " --json");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(again.out)["frames_written"], 0);
  EXPECT_EQ(LastAudit(merged_), merged_audit);
  EXPECT_EQ(Export(merged_), exported);

  // A shard left out is reported.
  const CliResult partial = Run("poses merge '" + merged_ + "' '" + Shard(1, 3) + "' --json");
  ASSERT_EQ(partial.code, 0) << partial.err;
  EXPECT_EQ(nlohmann::json::parse(partial.out)["learned_shards_missing"], 2);
}

TEST_F(LearnedShard, BadShardFilesAreRefusedByNameAndNothingIsWritten) {
  ASSERT_EQ(MakeShard(merged_, 1, 2).code, 0);
  ASSERT_EQ(MakeShard(merged_, 2, 2).code, 0);
  const int64_t before = LastAudit(merged_);
  auto refused = [&](const std::string& file, const std::string& why, const std::string& extra = "") {
    const CliResult r = Run("poses merge '" + merged_ + "' '" + Shard(1, 2) + "' '" + file + "'" + extra);
    EXPECT_EQ(r.code, 1) << file << ": " << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(why), std::string::npos) << r.err;
    EXPECT_EQ(LastAudit(merged_), before) << "a refused merge writes nothing, not even the good file";
  };
  const std::string whole = testing::SlurpFile(Shard(2, 2));
  const std::string cut = scratch_.File("cut.json");
  std::ofstream(cut) << whole.substr(0, whole.size() / 2);
  refused(cut, "truncated");
  nlohmann::json doc = nlohmann::json::parse(whole);
  doc["frames"].erase(doc["frames"].begin());
  const std::string damaged = scratch_.File("damaged.json");
  std::ofstream(damaged) << doc.dump(1);
  refused(damaged, "damaged or incomplete");

  // Another model: the same network with another card (any byte of either makes another model).
  const std::string card = scratch_.File("other.card.json");
  nlohmann::json card_doc = nlohmann::json::parse(testing::SlurpFile(kCard));
  card_doc["version"] = "0.1.0-other";
  std::ofstream(card) << card_doc.dump(1);
  const std::string other_model = scratch_.File("other_model.json");
  ASSERT_EQ(Run("register learned '" + merged_ + "' --model '" + kModel + "' --card '" + card +
                "' --stride 2 --shard 2/2 --out-poses '" + other_model + "'").code, 0);
  refused(other_model, "than shard file " + Shard(1, 2));  // two models in one merge
  {  // not the model asked for
    const CliResult r = Run("poses merge '" + merged_ + "' '" + other_model + "' --model '" + kModel + "'");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find(other_model), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("than the one given"), std::string::npos) << r.err;
    EXPECT_EQ(LastAudit(merged_), before);
  }

  // Another project made the same way.
  ASSERT_EQ(Run("synth --out '" + scratch_.File("other") +
                "' --frames 13 --size 192x160 --keyframe-every 6 --seed 77 --threads 1").code, 0);
  const std::string foreign = scratch_.File("foreign.json");
  ASSERT_EQ(Run("register learned '" + scratch_.File("other/project.twinlabel") + "' --model '" + kModel +
                "' --frames 1 --out-poses '" + foreign + "'").code, 0);
  refused(foreign, "another project");
  const std::string plain = scratch_.File("plain.json");
  ASSERT_EQ(Run("poses export '" + merged_ + "' --out '" + plain + "'").code, 0);
  refused(plain, "not the output of");

  // Stale: the sequence's calibration replaced after the shards were made.
  std::string calib = testing::SlurpFile(scratch_.File("scene/calib.yaml"));
  const size_t at = calib.find("data: [ ");
  ASSERT_NE(at, std::string::npos) << calib;
  calib.replace(at + 8, calib.find(',', at) - at - 8, "1.7e+02");
  std::ofstream(scratch_.File("calib2.yaml")) << calib;
  ASSERT_EQ(Run("calib set '" + merged_ + "' --sequence 1 --calib '" + scratch_.File("calib2.yaml") + "'").code, 0);
  const CliResult stale = Run("poses merge '" + merged_ + "' '" + Shard(2, 2) + "'");
  EXPECT_EQ(stale.code, 1);
  EXPECT_NE(stale.err.find(Shard(2, 2)), std::string::npos) << stale.err;
  EXPECT_NE(stale.err.find("stale"), std::string::npos) << stale.err;
  EXPECT_NE(stale.err.find("fx="), std::string::npos) << stale.err;

  // Usage: a shard file is not also written into the project.
  EXPECT_EQ(Run("register learned '" + merged_ + "' --model '" + kModel + "' --write --out-poses '" +
                scratch_.File("x.json") + "'").code, 2);
  EXPECT_EQ(Run("register learned '" + merged_ + "' --model '" + kModel + "' --shard 3/2 --out-poses '" +
                scratch_.File("x.json") + "'").code, 2);
}

}  // namespace
}  // namespace twinlabel
