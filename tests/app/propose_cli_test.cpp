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

  // (--neighbour-frames 0: each frame from its own tracked pose only; the neighbour start has its own test below.)
  const CliResult p = run("propose " + project + " --frames 0,3,6,9,10 --neighbour-frames 0 --json");  // 0 is a keyframe: skipped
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

// A frame whose own start is far off (its tracked pose 40 mm away) is proposed from the last proposal of the same run
// not graded not trusted, two frames before (start "neighbour"), and ends near the truth; without neighbour starts it
// does not. The same from the proposal two frames after it (the second pass, last frame first).
TEST(ProposeCli, AFarStartIsRescuedByTheNeighbouringFramesProposal) {
  twinlabel::testing::TestDir dir("propose_neighbour");
  auto run = [&](const std::string& args) { return twinlabel::testing::RunTwinlabel(args, dir.path()); };
  // At 640x512: at 320x256 the near start's proposal ends at about 1.9 px edge RMS, too near the not-trusted 2 px.
  const CliResult s = run("synth --out " + dir.File("scene") + " --frames 8 --size 640x512 --seed 6 --keyframe-every 100");
  ASSERT_EQ(s.code, 0) << s.err;
  const std::string project = dir.File("scene/project.twinlabel");
  auto gt = twinlabel::ReadPoseTrack(dir.File("scene/gt.json"));
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  {
    auto store = twinlabel::ProjectStore::Open(project);
    ASSERT_TRUE(store.ok()) << store.status().message();
    auto seq = (*store)->FindSequence("");
    ASSERT_TRUE(seq.ok());
    std::vector<twinlabel::FramePose> poses(3);
    poses[0].frame = 3;  // near: 3 mm, 2 deg
    poses[0].cam_from_twin = gt->frames.at(3).cam_from_twin *
                             Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitX())),
                                    Eigen::Vector3d(2, -2, 1));
    poses[2].frame = 7;  // near, as frame 3
    poses[2].cam_from_twin = gt->frames.at(7).cam_from_twin *
                             Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitX())),
                                    Eigen::Vector3d(2, -2, 1));
    poses[1].frame = 5;  // far: 40 mm along x, 20 deg
    poses[1].cam_from_twin = gt->frames.at(5).cam_from_twin *
                             Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY())),
                                    Eigen::Vector3d(40, 0, 0));
    for (auto& p : poses) p.source = twinlabel::PoseSource::kFused;
    ASSERT_TRUE((*store)->WriteFramePoses(seq->id, poses).ok());
  }
  auto offset_mm = [&](const nlohmann::json& j) {
    const auto& t = j["cam_from_twin"]["t"];
    const Eigen::Vector3d got(t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
    return (got - gt->frames.at(j["frame"].get<size_t>()).cam_from_twin.translation).norm();
  };
  const CliResult off = run("propose " + project + " --frames 5 --neighbour-frames 0 --json");
  ASSERT_EQ(off.code, 0) << off.err;
  const nlohmann::json without = nlohmann::json::parse(off.out);
  ASSERT_EQ(without["proposals"].size(), 1u) << off.out;
  EXPECT_GT(offset_mm(without["proposals"][0]), 10.0) << "the far start was snapped to the truth on its own";

  const CliResult on = run("propose " + project + " --frames 3,5 --json");
  ASSERT_EQ(on.code, 0) << on.err;
  const nlohmann::json with = nlohmann::json::parse(on.out);
  ASSERT_EQ(with["proposals"].size(), 2u) << on.out;
  EXPECT_EQ(with["proposals"][0]["start"], "tracked");
  std::printf("[ neighbour ] frame 3: %s, edge RMS %.2f px; frame 5: %s from %s\n", with["proposals"][0]["grade"].get<std::string>().c_str(), with["proposals"][0]["figures"]["edge_rms_px"].get<double>(), with["proposals"][1]["grade"].get<std::string>().c_str(), with["proposals"][1]["start"].get<std::string>().c_str());
  EXPECT_LT(offset_mm(with["proposals"][0]), 3.0) << with["proposals"][0].dump();
  EXPECT_EQ(with["proposals"][1]["start"], "neighbour") << with["proposals"][0]["figures"].dump() << "\n" << with["proposals"][1]["figures"].dump();
  EXPECT_LT(offset_mm(with["proposals"][1]), 3.0) << with["proposals"][1].dump();

  // Frame 5 first, from its far start only (the proposal above is not a start of this run); frame 7 near.
  const CliResult back = run("propose " + project + " --frames 5,7 --json");
  ASSERT_EQ(back.code, 0) << back.err;
  const nlohmann::json after = nlohmann::json::parse(back.out);
  ASSERT_EQ(after["proposals"].size(), 2u) << back.out;
  EXPECT_LT(offset_mm(after["proposals"][1]), 3.0) << after["proposals"][1].dump();
  EXPECT_EQ(after["proposals"][0]["start"], "neighbour") << after["proposals"][0]["figures"].dump();
  EXPECT_LT(offset_mm(after["proposals"][0]), 3.0) << after["proposals"][0].dump();
  EXPECT_EQ(run("propose " + project + " --frames 3 --neighbour-frames -1").code, 2);
}

}  // namespace
