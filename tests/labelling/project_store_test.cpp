#include "labelling/project_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RandomPose;
using testing_util::ReadBytes;
using testing_util::TempDir;

SequenceRecord MakeSequence(const TempDir& dir, int64_t frames = 1000) {
  SequenceRecord s;
  s.video_path = dir.File("videos/case01.mp4");
  s.calibration_path = dir.File("calib.yaml");
  s.patient_id = "P001";
  s.side = "left";
  s.fps = 25.0;
  s.frame_count = frames;
  s.width = 640;
  s.height = 512;
  s.fx = 500;
  s.fy = 505;
  s.cx = 319.5;
  s.cy = 255.5;
  s.dist = {-0.1, 0.01, 0, 0, 0};
  return s;
}

std::unique_ptr<ProjectStore> MakeProject(const TempDir& dir, int64_t* sequence_id, int64_t frames = 1000) {
  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  EXPECT_TRUE(store.ok()) << store.status().message();
  (*store)->set_author("tester");
  auto id = (*store)->AddSequence(MakeSequence(dir, frames));
  EXPECT_TRUE(id.ok()) << id.status().message();
  *sequence_id = *id;
  return std::move(*store);
}

TEST(ProjectStore, CreateReopenKeepsEverything) {
  TempDir dir;
  const std::string path = dir.File("p.twinlabel");
  std::mt19937 rng(1);
  const Rigid3 key_pose = RandomPose(rng);
  const Rigid3 proto = RandomPose(rng);
  int64_t seq_id = 0, twin_id = 0;
  {
    auto store = ProjectStore::Create(path);
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_FALSE((*store)->read_only());
    EXPECT_FALSE(ProjectStore::Create(path).ok());  // exists
    (*store)->set_author("alice");
    TwinRecord twin;
    twin.name = "kidney twin";
    twin.description_path = dir.File("twin/twin.json");
    twin.prototype_from_twin = proto;
    TwinStructureRecord parenchyma;
    parenchyma.name = "parenchyma";
    parenchyma.role = StructureRole::kParenchyma;
    parenchyma.file = "kidney.ply";
    parenchyma.color = Eigen::Vector3f(0.9f, 0.2f, 0.1f);
    parenchyma.opacity = 0.5f;
    TwinStructureRecord tumour = parenchyma;
    tumour.name = "tumour";
    tumour.role = StructureRole::kTumour;
    tumour.visible = false;
    twin.structures = {parenchyma, tumour};
    auto tid = (*store)->AddTwin(twin);
    ASSERT_TRUE(tid.ok()) << tid.status().message();
    twin_id = *tid;
    SequenceRecord seq = MakeSequence(dir);
    seq.twin_id = twin_id;
    auto sid = (*store)->AddSequence(seq);
    ASSERT_TRUE(sid.ok()) << sid.status().message();
    seq_id = *sid;
    KeyframeRecord k;
    k.sequence_id = seq_id;
    k.frame = 300;
    k.cam_from_twin = key_pose;
    k.note = "hilum visible";
    k.phase = SurgicalPhase::kVascularDissection;
    ASSERT_TRUE((*store)->PutKeyframe(k).ok());
    ASSERT_TRUE((*store)->SetSetting("threshold.translation_mm", "2.5").ok());
    ASSERT_TRUE((*store)->SetUiState("last_frame", "300").ok());
  }
  auto store = ProjectStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto seqs = (*store)->ListSequences();
  ASSERT_TRUE(seqs.ok());
  ASSERT_EQ(seqs->size(), 1u);
  const SequenceRecord& s = seqs->front();
  EXPECT_EQ(s.name, "case01");
  EXPECT_EQ(s.video_path, "videos/case01.mp4");  // relative to the project folder
  EXPECT_EQ(s.calibration_path, "calib.yaml");
  EXPECT_EQ((*store)->ResolvePath(s.video_path), dir.File("videos/case01.mp4"));
  EXPECT_EQ(s.twin_id, twin_id);
  EXPECT_EQ(s.side, "left");
  EXPECT_EQ(s.patient_id, "P001");
  EXPECT_EQ(s.frame_count, 1000);
  EXPECT_DOUBLE_EQ(s.fy, 505);
  EXPECT_EQ(s.dist.size(), 5u);
  auto twin = (*store)->GetTwin(twin_id);
  ASSERT_TRUE(twin.ok());
  EXPECT_EQ(twin->description_path, "twin/twin.json");
  ASSERT_EQ(twin->structures.size(), 2u);
  EXPECT_EQ(twin->structures[1].role, StructureRole::kTumour);
  EXPECT_FALSE(twin->structures[1].visible);
  EXPECT_NEAR(twin->structures[0].opacity, 0.5f, 1e-6);
  ASSERT_TRUE(twin->prototype_from_twin.has_value());
  EXPECT_TRUE(twin->prototype_from_twin->IsApprox(proto, 1e-12, 1e-12));
  auto key = (*store)->GetKeyframe(seq_id, 300);
  ASSERT_TRUE(key.ok());
  ASSERT_TRUE(key->has_value());
  EXPECT_TRUE((*key)->cam_from_twin.IsApprox(key_pose, 1e-12, 1e-12));
  EXPECT_EQ((*key)->author, "alice");
  EXPECT_EQ((*key)->note, "hilum visible");
  EXPECT_EQ((*key)->phase, SurgicalPhase::kVascularDissection);
  EXPECT_EQ((*key)->source, PoseSource::kManual);
  EXPECT_FALSE((*key)->created_at.empty());
  auto threshold = (*store)->GetSetting("threshold.translation_mm");
  ASSERT_TRUE(threshold.ok());
  EXPECT_EQ(threshold->value_or(""), "2.5");
  EXPECT_EQ((*store)->GetSetting("ui.last_frame")->value_or(""), "300");
  EXPECT_FALSE((*store)->GetSetting("missing")->has_value());
}

TEST(ProjectStore, SequenceNamesAndLookup) {
  TempDir dir;
  int64_t first = 0;
  auto store = MakeProject(dir, &first);
  auto second = store->AddSequence(MakeSequence(dir));
  ASSERT_TRUE(second.ok());
  auto seqs = store->ListSequences();
  ASSERT_EQ(seqs->size(), 2u);
  EXPECT_EQ((*seqs)[1].name, "case01_2");
  EXPECT_FALSE(store->FindSequence("").ok());  // ambiguous
  EXPECT_EQ(store->FindSequence("case01_2")->id, *second);
  EXPECT_EQ(store->FindSequence(std::to_string(first))->name, "case01");
  auto missing = store->FindSequence("nope");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("case01_2"), std::string::npos);
  SequenceRecord bad = MakeSequence(dir);
  bad.side = "middle";
  EXPECT_FALSE(store->AddSequence(bad).ok());
  bad = MakeSequence(dir);
  bad.name = "case01";
  EXPECT_FALSE(store->AddSequence(bad).ok());  // duplicate name
}

TEST(ProjectStore, BulkFramePosesRoundTripAndReplace) {
  TempDir dir;
  int64_t seq = 0;
  auto store = MakeProject(dir, &seq, 5000);
  std::mt19937 rng(2);
  std::vector<FramePose> poses;
  for (int i = 0; i < 5000; ++i) {
    FramePose p;
    p.frame = i;
    p.cam_from_twin = RandomPose(rng);
    p.source = i % 2 ? PoseSource::kTrackedForward : PoseSource::kFused;
    p.quality.inliers = i % 7 == 0 ? -1 : i;
    p.quality.inlier_ratio = 0.5;
    p.quality.reprojection_px = i % 5 == 0 ? std::numeric_limits<double>::quiet_NaN() : 0.25 * i;
    p.quality.confidence = 0.9;
    poses.push_back(p);
  }
  ASSERT_TRUE(store->WriteFramePoses(seq, poses).ok());
  auto back = store->ReadFramePoses(seq);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    const FramePose& a = poses[i];
    const FramePose& b = (*back)[i];
    ASSERT_EQ(a.frame, b.frame);
    ASSERT_TRUE(a.cam_from_twin.IsApprox(b.cam_from_twin, 1e-12, 1e-12)) << i;
    ASSERT_EQ(a.source, b.source);
    ASSERT_EQ(a.quality.inliers, b.quality.inliers);
    ASSERT_EQ(std::isnan(a.quality.reprojection_px), std::isnan(b.quality.reprojection_px));
    ASSERT_TRUE(std::isnan(b.quality.visible_fraction));
  }
  auto range = store->ReadFramePoses(seq, 100, 199);
  ASSERT_EQ(range->size(), 100u);
  EXPECT_EQ(range->front().frame, 100);
  EXPECT_EQ(range->back().frame, 199);
  // Replacing a frame keeps one row per frame.
  FramePose fix = poses[150];
  fix.source = PoseSource::kRegisteredIcp;
  fix.cam_from_twin = Rigid3::Identity();
  fix.cam_from_twin.translation.z() = 90;
  ASSERT_TRUE(store->WriteFramePoses(seq, {fix}).ok());
  EXPECT_EQ(*store->CountFramePoses(seq), 5000);
  auto one = store->ReadFramePose(seq, 150);
  ASSERT_TRUE(one.ok() && one->has_value());
  EXPECT_EQ((*one)->source, PoseSource::kRegisteredIcp);
  EXPECT_NEAR((*one)->cam_from_twin.translation.z(), 90, 1e-12);
  auto removed = store->DeleteFramePoses(seq, 0, 999, PoseSource::kFused);
  ASSERT_TRUE(removed.ok());
  EXPECT_EQ(*removed, 499);  // even frames of 0..999 except 150 (now ICP)
  EXPECT_EQ(*store->CountFramePoses(seq), 5000 - 499);
}

TEST(ProjectStore, DisagreementAndTrackArrivalsRoundTrip) {
  TempDir dir;
  int64_t seq = 0;
  auto store = MakeProject(dir, &seq, 200);
  std::mt19937 rng(3);
  FramePose fused;
  fused.frame = 10;
  fused.cam_from_twin = RandomPose(rng);
  fused.quality.confidence = 0.8;
  fused.quality.disagreement_mm = 2.5;
  FramePose forward = fused;
  forward.frame = 11;
  forward.source = PoseSource::kTrackedForward;
  forward.quality.disagreement_mm = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(store->WriteFramePoses(seq, {fused, forward}).ok());
  std::vector<TrackArrival> arrivals(2);
  arrivals[0] = {100, 0, RandomPose(rng), 1.25};
  arrivals[1] = {0, 100, RandomPose(rng), 0.5};
  ASSERT_TRUE(store->WriteTrackArrivals(seq, arrivals).ok());
  arrivals[0].residual_mm = 4.0;  // re-tracking replaces by (keyframe, from_keyframe)
  ASSERT_TRUE(store->WriteTrackArrivals(seq, {arrivals[0]}).ok());

  store.reset();
  auto reopened = ProjectStore::Open(dir.File("p.twinlabel"));
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  auto poses = (*reopened)->ReadFramePoses(seq);
  ASSERT_TRUE(poses.ok());
  ASSERT_EQ(poses->size(), 2u);
  EXPECT_DOUBLE_EQ((*poses)[0].quality.disagreement_mm, 2.5);
  EXPECT_TRUE(std::isnan((*poses)[1].quality.disagreement_mm));
  auto read = (*reopened)->ReadTrackArrivals(seq);
  ASSERT_TRUE(read.ok()) << read.status().message();
  ASSERT_EQ(read->size(), 2u);
  EXPECT_EQ((*read)[0].keyframe, 0);
  EXPECT_EQ((*read)[0].from_keyframe, 100);
  EXPECT_DOUBLE_EQ((*read)[1].residual_mm, 4.0);
  EXPECT_LT(RotationDistance((*read)[1].cam_from_twin, arrivals[0].cam_from_twin), 1e-12);

  // Bad arrivals are refused whole.
  TrackArrival self{50, 50, RandomPose(rng), 0.0};
  TrackArrival beyond{250, 100, RandomPose(rng), 0.0};
  TrackArrival nan{100, 0, RandomPose(rng), std::numeric_limits<double>::quiet_NaN()};
  for (const TrackArrival& bad : {self, beyond, nan}) {
    EXPECT_FALSE((*reopened)->WriteTrackArrivals(seq, {arrivals[1], bad}).ok());
  }
  EXPECT_EQ((*reopened)->ReadTrackArrivals(seq)->size(), 2u);
}

TEST(ProjectStore, RejectsNanPosesAtTheBoundaryAndWritesNothing) {
  TempDir dir;
  int64_t seq = 0;
  auto store = MakeProject(dir, &seq, 100);
  std::mt19937 rng(3);
  std::vector<FramePose> poses(10);
  for (int i = 0; i < 10; ++i) {
    poses[i].frame = i;
    poses[i].cam_from_twin = RandomPose(rng);
  }
  poses[7].cam_from_twin.translation.y() = std::numeric_limits<double>::quiet_NaN();
  const auto audit_before = store->ReadAudit()->size();
  Status s = store->WriteFramePoses(seq, poses);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("frame 7"), std::string::npos) << s.message();
  EXPECT_EQ(*store->CountFramePoses(seq), 0);
  poses[7].cam_from_twin.translation.y() = 0;
  poses[7].cam_from_twin.rotation.coeffs() << std::numeric_limits<double>::infinity(), 0, 0, 1;
  EXPECT_FALSE(store->WriteFramePoses(seq, poses).ok());
  poses[7].cam_from_twin = Rigid3::Identity();
  poses[9].frame = 100;  // beyond the 100-frame sequence
  s = store->WriteFramePoses(seq, poses);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("beyond the end"), std::string::npos) << s.message();
  EXPECT_EQ(*store->CountFramePoses(seq), 0);
  KeyframeRecord k;
  k.sequence_id = seq;
  k.frame = 3;
  k.cam_from_twin.translation.x() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(store->PutKeyframe(k).ok());
  EXPECT_FALSE(store->GetKeyframe(seq, 3)->has_value());
  EXPECT_EQ(store->ReadAudit()->size(), audit_before);
  EXPECT_FALSE(store->WriteFramePoses(seq + 100, {}).ok());  // unknown sequence
}

TEST(ProjectStore, AuditLogRecordsEveryEditWithBeforeAndAfter) {
  TempDir dir;
  int64_t seq = 0;
  auto store = MakeProject(dir, &seq);
  store->set_author("bob");
  std::mt19937 rng(4);
  KeyframeRecord k;
  k.sequence_id = seq;
  k.frame = 42;
  k.cam_from_twin = RandomPose(rng);
  const int64_t last_id = store->ReadAudit()->back().id;
  ASSERT_TRUE(store->PutKeyframe(k).ok());
  const Rigid3 first_pose = k.cam_from_twin;
  k.cam_from_twin = RandomPose(rng);
  k.note = "moved";
  ASSERT_TRUE(store->PutKeyframe(k, "edit_keyframe_pose").ok());
  ASSERT_TRUE(store->DeleteKeyframe(seq, 42).ok());
  ASSERT_TRUE(store->DeleteKeyframe(seq, 42).ok());  // absent: no row
  auto audit = store->ReadAudit(last_id);
  ASSERT_TRUE(audit.ok());
  ASSERT_EQ(audit->size(), 3u);
  EXPECT_EQ((*audit)[0].action, "set_keyframe");
  EXPECT_EQ((*audit)[0].author, "bob");
  EXPECT_EQ((*audit)[0].target, "sequence " + std::to_string(seq) + " frame 42");
  EXPECT_EQ((*audit)[0].before_json, "null");
  const auto after0 = nlohmann::json::parse((*audit)[0].after_json);
  EXPECT_NEAR(after0["t"][2].get<double>(), first_pose.translation.z(), 1e-9);
  EXPECT_EQ((*audit)[1].action, "edit_keyframe_pose");
  const auto before1 = nlohmann::json::parse((*audit)[1].before_json);
  const auto after1 = nlohmann::json::parse((*audit)[1].after_json);
  EXPECT_NEAR(before1["t"][0].get<double>(), first_pose.translation.x(), 1e-9);
  EXPECT_EQ(after1["note"], "moved");
  EXPECT_EQ(before1["created_at"], after1["created_at"]);  // creation time kept
  EXPECT_EQ((*audit)[2].action, "remove_keyframe");
  EXPECT_EQ((*audit)[2].after_json, "null");
  EXPECT_FALSE((*audit)[2].time.empty());
  // Bulk writes are summarised in one row.
  std::vector<FramePose> poses(50);
  for (int i = 0; i < 50; ++i) poses[i].frame = 10 + i, poses[i].source = PoseSource::kTrackedBackward;
  ASSERT_TRUE(store->WriteFramePoses(seq, poses).ok());
  audit = store->ReadAudit(last_id);
  ASSERT_EQ(audit->size(), 4u);
  const auto bulk = nlohmann::json::parse(audit->back().after_json);
  EXPECT_EQ(bulk["count"], 50);
  EXPECT_EQ(bulk["first"], 10);
  EXPECT_EQ(bulk["last"], 59);
  EXPECT_EQ(bulk["by_source"]["tracked_backward"], 50);
  // The log is append-only, even for someone with a raw connection.
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(store->path().c_str(), &raw), SQLITE_OK);
  EXPECT_NE(sqlite3_exec(raw, "UPDATE audit_log SET author = 'mallory'", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_NE(sqlite3_exec(raw, "DELETE FROM audit_log", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(raw);
  EXPECT_EQ(store->ReadAudit(last_id)->front().author, "bob");
}

TEST(ProjectStore, RunInTransactionRollsBackAWholeGroup) {
  TempDir dir;
  int64_t seq = 0;
  auto store = MakeProject(dir, &seq);
  KeyframeRecord a;
  a.sequence_id = seq;
  a.frame = 1;
  KeyframeRecord b = a;
  b.frame = 2;
  const size_t audit_rows = store->ReadAudit()->size();
  Status s = store->RunInTransaction([&]() -> Status {
    if (Status t = store->PutKeyframe(a); !t.ok()) return t;
    if (Status t = store->PutKeyframe(b); !t.ok()) return t;
    return Status::Error("user cancelled");
  });
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(store->ListKeyframes(seq)->empty());
  EXPECT_EQ(store->ReadAudit()->size(), audit_rows);
  s = store->RunInTransaction([&]() -> Status {
    if (Status t = store->PutKeyframe(a); !t.ok()) return t;
    return store->PutKeyframe(b);
  });
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(store->ListKeyframes(seq)->size(), 2u);
  EXPECT_EQ(store->ReadAudit()->size(), audit_rows + 2);
}

TEST(ProjectStore, AnomaliesReplaceKeepsReviewedFlags) {
  TempDir dir;
  int64_t seq = 0;
  auto store = MakeProject(dir, &seq);
  AnomalyRecord jump;
  jump.type = "abrupt_translation";
  jump.first = 10;
  jump.last = 12;
  jump.severity = 3.5;
  jump.value = 8.2;
  AnomalyRecord weak = jump;
  weak.type = "weak_tracking";
  weak.first = 40;
  weak.last = 80;
  auto ids = store->AddAnomalies(seq, {jump, weak});
  ASSERT_TRUE(ids.ok()) << ids.status().message();
  ASSERT_EQ(ids->size(), 2u);
  ASSERT_TRUE(store->ReviewAnomaly((*ids)[0], ReviewState::kAccepted, "real camera motion").ok());
  EXPECT_FALSE(store->ReviewAnomaly(9999, ReviewState::kFixed, "").ok());
  AnomalyRecord fresh = weak;
  fresh.first = 500;
  fresh.last = 501;
  ASSERT_TRUE(store->ReplaceAnomalies(seq, {fresh}).ok());
  auto list = store->ListAnomalies(seq);
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].type, "abrupt_translation");
  EXPECT_EQ((*list)[0].review, ReviewState::kAccepted);
  EXPECT_EQ((*list)[0].note, "real camera motion");
  EXPECT_EQ((*list)[0].author, "tester");
  EXPECT_EQ((*list)[1].first, 500);
  EXPECT_EQ((*list)[1].review, ReviewState::kOpen);
  AnomalyRecord bad = jump;
  bad.last = 5;  // before first
  EXPECT_FALSE(store->AddAnomalies(seq, {bad}).ok());
  auto summary = store->Summarise();
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->front().num_anomalies, 2);
  EXPECT_EQ(summary->front().num_open_anomalies, 1);
}

}  // namespace
}  // namespace twinlabel
