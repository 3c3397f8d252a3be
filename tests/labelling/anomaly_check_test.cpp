#include "labelling/anomaly_check.h"

#include <gtest/gtest.h>

#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

TEST(AnomalyCheck, CleanGroundTruthHasNoFlagsAndATeleportIsStored) {
  auto p = testing::MakeSynthProject("check", 36);
  auto clean = RunAnomalyCheck(*p.store, p.sequence);
  ASSERT_TRUE(clean.ok()) << clean.status().message();
  EXPECT_EQ(clean->frames_checked, 36);
  EXPECT_TRUE(clean->open.empty()) << clean->open.front().type << " at " << clean->open.front().first;

  // Teleport frame 20 by 40 mm and put frame 30 behind the camera.
  FramePose teleport{20, p.gt.frames[20].cam_from_twin, PoseSource::kFused, {}};
  teleport.cam_from_twin.translation.x() += 40;
  FramePose behind{29, p.gt.frames[29].cam_from_twin, PoseSource::kFused, {}};
  behind.cam_from_twin.translation.z() = -100;
  ASSERT_TRUE(p.store->WriteFramePoses(p.sequence.id, {teleport, behind}).ok());
  auto flagged = RunAnomalyCheck(*p.store, p.sequence);
  ASSERT_TRUE(flagged.ok());
  auto has = [&](const std::string& type, int64_t first) {
    return std::any_of(flagged->open.begin(), flagged->open.end(),
                       [&](const AnomalyRecord& a) { return a.type == type && a.first == first; });
  };
  EXPECT_TRUE(has("abrupt_translation", 20));
  EXPECT_TRUE(has("behind_camera", 29));  // (its jump in depth is also abrupt)
  auto stored = p.store->ListAnomalies(p.sequence.id);
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->size(), flagged->open.size());

  // A reviewed flag survives a re-run; the open ones are replaced, not duplicated.
  ASSERT_TRUE(p.store->ReviewAnomaly(stored->front().id, ReviewState::kAccepted, "instrument bump").ok());
  auto again = RunAnomalyCheck(*p.store, p.sequence);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->reviewed_kept, 1);
  auto after = p.store->ListAnomalies(p.sequence.id);
  EXPECT_EQ(after->size(), again->open.size() + 1);
  std::filesystem::remove_all(p.dir);
}

TEST(AnomalyCheck, SettingsOverrideThresholdsAndBadOnesAreRejected) {
  auto p = testing::MakeSynthProject("check_settings", 12);
  ASSERT_TRUE(p.store->SetSetting("anomaly.translation_cap_mm", "25").ok());
  auto o = AnomalyOptionsFromSettings(*p.store);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->translation_cap_mm, 25);
  ASSERT_TRUE(p.store->SetSetting("anomaly.translation_cap_mm", "lots").ok());
  EXPECT_FALSE(AnomalyOptionsFromSettings(*p.store).ok());
  ASSERT_TRUE(p.store->SetSetting("anomaly.translation_cap_mm", "25").ok());
  ASSERT_TRUE(p.store->SetSetting("anomaly.no_such_threshold", "1").ok());
  auto bad = AnomalyOptionsFromSettings(*p.store);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("anomaly.no_such_threshold"), std::string::npos);
  std::filesystem::remove_all(p.dir);
}

}  // namespace
}  // namespace twinlabel
