// `twinlabel propose` and `twinlabel proposals` end to end on a small synthetic project: tracked poses 4-6 mm off
// the truth as the starts, proposals stored pending (not keyframes), listed, accepted (a keyframe with provenance
// registered_icp, audited, its proposal marked accepted), rejected, batch-accepted by grade, and clear refusals.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>

#include "assets/pose_track.h"
#include "labelling/project_store.h"
#include "tests/app/cli_test_util.h"

namespace {

using twinlabel::Rigid3;
using twinlabel::testing::CliResult;

TEST(ProposeCli, ProposesPendingKeyframesThatBecomeKeyframesOnlyWhenAccepted) {
  twinlabel::testing::TestDir dir("propose");
  auto run = [&](const std::string& args) { return twinlabel::testing::RunTwinlabel(args, dir.path()); };
  const CliResult s = run("synth --out " + dir.File("scene") + " --frames 12 --size 320x256 --seed 4 --keyframe-every 100");
  ASSERT_EQ(s.code, 0) << s.err;
  const std::string project = dir.File("scene/project.twinlabel");
  auto gt = twinlabel::ReadPoseTrack(dir.File("scene/gt.json"));
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  int64_t sequence_id = 0;
  {
    auto store = twinlabel::ProjectStore::Open(project);
    ASSERT_TRUE(store.ok()) << store.status().message();
    auto seq = (*store)->FindSequence("");
    ASSERT_TRUE(seq.ok());
    sequence_id = seq->id;
    std::vector<twinlabel::FramePose> poses;
    for (int f : {3, 6, 9}) {
      twinlabel::FramePose p;
      p.frame = f;
      p.source = twinlabel::PoseSource::kFused;
      p.cam_from_twin = gt->frames.at(static_cast<size_t>(f)).cam_from_twin *
                        Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.06, Eigen::Vector3d(1, 1, 0).normalized())),
                               Eigen::Vector3d(3, -2, 3));
      poses.push_back(p);
    }
    ASSERT_TRUE((*store)->WriteFramePoses(sequence_id, poses).ok());
  }
  EXPECT_EQ(run("propose " + project).code, 1);  // no frame selection
  EXPECT_EQ(run("propose " + project + " --every 3 --frames 1,2").code, 2);
  const CliResult bad = run("propose " + project + " --frames 3,99");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("outside"), std::string::npos) << bad.err;

  const CliResult p = run("propose " + project + " --frames 0,3,6,9,10 --json");  // 0 is a keyframe: skipped
  ASSERT_EQ(p.code, 0) << p.err;
  const nlohmann::json doc = nlohmann::json::parse(p.out);
  ASSERT_EQ(doc["proposals"].size(), 3u) << p.out;
  ASSERT_EQ(doc["failed"].size(), 1u);  // frame 10 has no tracked pose and no model was given
  EXPECT_EQ(doc["failed"][0]["frame"], 10);
  for (const auto& j : doc["proposals"]) {
    EXPECT_EQ(j["state"], "pending");
    EXPECT_EQ(j["start"], "tracked");
    EXPECT_TRUE(j["figures"].contains("edge_rms_px"));
  }
  {
    auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
    EXPECT_EQ((*store)->ListKeyframes(sequence_id)->size(), 1u);  // frame 0's: pending proposals are not keyframes
  }
  const CliResult listed = run("proposals " + project);
  ASSERT_EQ(listed.code, 0) << listed.err;
  EXPECT_NE(listed.out.find("3 proposals, 3 pending"), std::string::npos) << listed.out;

  const int64_t first = doc["proposals"][0]["id"], second = doc["proposals"][1]["id"];
  const CliResult accepted = run("proposals " + project + " --accept " + std::to_string(first) + " --author expert");
  ASSERT_EQ(accepted.code, 0) << accepted.err;
  const CliResult again = run("proposals " + project + " --accept " + std::to_string(first));
  EXPECT_EQ(again.code, 1);
  EXPECT_NE(again.err.find("already accepted"), std::string::npos) << again.err;
  EXPECT_EQ(run("proposals " + project + " --accept x").code, 2);
  EXPECT_EQ(run("proposals " + project + " --accept 999").code, 1);
  ASSERT_EQ(run("proposals " + project + " --reject " + std::to_string(second) + " --note wrong").code, 0);
  {
    auto store = twinlabel::ProjectStore::Open(project, twinlabel::OpenMode::kReadOnly);
    auto keyframes = (*store)->ListKeyframes(sequence_id);
    ASSERT_TRUE(keyframes.ok());
    ASSERT_EQ(keyframes->size(), 2u);
    const twinlabel::KeyframeRecord& k = (*keyframes)[1];
    EXPECT_EQ(k.frame, doc["proposals"][0]["frame"].get<int64_t>());
    EXPECT_EQ(k.source, twinlabel::PoseSource::kRegisteredIcp);
    EXPECT_EQ(k.author, "expert");
    auto rejected = (*store)->GetKeyframeProposal(second);
    ASSERT_TRUE(rejected.ok() && rejected->has_value());
    EXPECT_EQ((*rejected)->state, twinlabel::ProposalState::kRejected);
    EXPECT_EQ((*rejected)->note, "wrong");
    bool audited = false;
    const auto audit = (*store)->ReadAudit();  // kept alive: the loop must not run over a destroyed temporary
    ASSERT_TRUE(audit.ok());
    for (const auto& e : *audit) audited |= e.action == "accept_proposal";
    EXPECT_TRUE(audited);
  }
  // The batch acceptance takes only pending proposals of the grade asked for.
  const CliResult batch = run("proposals " + project + " --accept-grade review --json");
  ASSERT_EQ(batch.code, 0) << batch.err;
  const nlohmann::json third = doc["proposals"][2];
  const size_t expected = third["grade"] == "review" ? 1u : 0u;
  EXPECT_EQ(nlohmann::json::parse(batch.out)["accepted"].size(), expected);
  EXPECT_EQ(run("proposals " + project + " --accept-grade not_trusted").code, 1);
  EXPECT_EQ(run("proposals " + project + " --accept-grade great").code, 2);
}

}  // namespace
