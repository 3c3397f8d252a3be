// Stereo sequences in the project (schema v3): the right view and stereo calibration are checked and stored
// relative to the project, audited, refused when they do not fit the sequence; a v2 project migrates (and can then
// take a right view); a project of a newer schema than the build is refused.
#include "labelling/sequence_stereo.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <opencv2/core.hpp>

#include <filesystem>

#include "assets/synth_writer.h"
#include "labelling/project_setup.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing_util::RawExec;
using testing_util::TempDir;

// A small stereo scene (video.mp4, right.mp4, stereo calib.yaml) and a project with its left view as a sequence.
struct Fixture {
  SynthWriteResult files;
  std::string project;
  int64_t sequence_id = 0;
};

Fixture MakeFixture(const std::string& base, int frames = 6) {
  std::filesystem::create_directories(base);
  SynthSceneOptions so;
  so.preset = SynthPreset::kStereo;
  so.num_frames = frames;
  so.width = 160;
  so.height = 128;
  so.seed = 2;
  auto written = WriteSynthScene(base + "/scene", MakeSynthScene(so));
  if (!written.ok()) throw std::runtime_error(written.status().message());
  Fixture f;
  f.files = *written;
  f.project = base + "/p.twinlabel";
  auto store = ProjectStore::Create(f.project);
  if (!store.ok()) throw std::runtime_error(store.status().message());
  AddSequenceOptions add;
  add.video_path = f.files.video_path;
  add.calibration_path = f.files.calibration_path;
  add.twin_path = f.files.twin_path;
  auto seq = AddSequenceFromFiles(**store, add);
  if (!seq.ok()) throw std::runtime_error(seq.status().message());
  f.sequence_id = seq->sequence.id;
  return f;
}

TEST(SequenceStereo, AttachedRightViewIsStoredRelativeAuditedAndLoaded) {
  TempDir dir;
  Fixture f = MakeFixture(dir.File("a"));
  auto store = ProjectStore::Open(f.project);
  ASSERT_TRUE(store.ok());
  auto seq = (*store)->GetSequence(f.sequence_id);
  ASSERT_TRUE(seq.ok());
  auto none = LoadSequenceStereo(**store, *seq);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());

  AttachStereoOptions o;
  o.right_video_path = f.files.right_video_path;
  auto attached = AttachStereoFromFiles(**store, f.sequence_id, o);
  ASSERT_TRUE(attached.ok()) << attached.status().message();
  EXPECT_EQ(attached->right_video_path, "scene/right.mp4");  // beside a/p.twinlabel  // relative to the project folder
  EXPECT_EQ(attached->calibration_path, "");                 // the sequence's own (stereo) calibration
  auto audit = (*store)->ReadAudit();
  ASSERT_TRUE(audit.ok());
  EXPECT_EQ(audit->back().action, "set_sequence_stereo");

  store->reset();
  auto reopened = ProjectStore::Open(f.project, OpenMode::kReadOnly);
  ASSERT_TRUE(reopened.ok());
  auto loaded = LoadSequenceStereo(**reopened, *seq);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  ASSERT_TRUE(loaded->has_value());
  EXPECT_EQ(std::filesystem::path((*loaded)->right_video), std::filesystem::path(f.files.right_video_path));
  EXPECT_TRUE((*loaded)->stereo.IsStereo());
  EXPECT_NEAR((*loaded)->stereo.right_from_left->translation.norm(), 4.5, 1e-6);
  // Read-only: refused, nothing written.
  EXPECT_FALSE(AttachStereoFromFiles(**reopened, f.sequence_id, o).ok());
}

TEST(SequenceStereo, RefusesWhatDoesNotFitTheSequence) {
  TempDir dir;
  Fixture f = MakeFixture(dir.File("a"));
  auto store = ProjectStore::Open(f.project);
  ASSERT_TRUE(store.ok());
  AttachStereoOptions o;
  auto r = AttachStereoFromFiles(**store, f.sequence_id, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("right video"), std::string::npos);

  o.right_video_path = f.files.right_video_path;
  o.layout = "interlaced";
  r = AttachStereoFromFiles(**store, f.sequence_id, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("two-files"), std::string::npos) << r.status().message();

  // A mono calibration (the stereo file without its right camera).
  o.layout = "two-files";
  const std::string mono = dir.File("mono.yaml");
  {
    cv::FileStorage in(f.files.calibration_path, cv::FileStorage::READ);
    cv::FileStorage out(mono, cv::FileStorage::WRITE);
    cv::Mat K, D;
    in["camera_matrix"] >> K;
    in["distortion_coefficients"] >> D;
    out << "camera_matrix" << K << "distortion_coefficients" << D << "image_width" << 160 << "image_height" << 128;
  }
  o.calibration_path = mono;
  r = AttachStereoFromFiles(**store, f.sequence_id, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("mono calibration"), std::string::npos) << r.status().message();

  // A right video of another length.
  Fixture g = MakeFixture(dir.File("b"), 4);
  o.calibration_path.clear();
  o.right_video_path = g.files.right_video_path;
  r = AttachStereoFromFiles(**store, f.sequence_id, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("4 frames"), std::string::npos) << r.status().message();

  o.right_video_path = dir.File("missing.mp4");
  EXPECT_FALSE(AttachStereoFromFiles(**store, f.sequence_id, o).ok());
  EXPECT_FALSE(AttachStereoFromFiles(**store, 99, AttachStereoOptions{f.files.right_video_path}).ok());

  auto seq = (*store)->GetSequence(f.sequence_id);
  ASSERT_TRUE(seq.ok());
  auto none = LoadSequenceStereo(**store, *seq);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());  // nothing was stored by the refusals
}

TEST(SequenceStereo, Version2ProjectsMigrateAndNewerSchemasAreRefused) {
  TempDir dir;
  Fixture f = MakeFixture(dir.File("a"));
  EXPECT_EQ(ProjectStore::SchemaVersion(), 6);
  // Back to the v2 layout: no sequence_stereo table (and none of v4's, v5's or v6's additions).
  RawExec(f.project, "PRAGMA journal_mode = DELETE; DROP TABLE keyframe_proposals; DROP TABLE observed_contours;"
                     "DROP TABLE sequence_stereo; DROP TABLE track_gaps;"
                     "ALTER TABLE frame_poses DROP COLUMN reacquired; ALTER TABLE anomalies DROP COLUMN reviewed_digest;"
                     "PRAGMA user_version = 2;");
  {
    auto store = ProjectStore::Open(f.project);
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_TRUE(std::filesystem::exists(f.project + ".v2.bak"));
    auto seq = (*store)->GetSequence(f.sequence_id);
    ASSERT_TRUE(seq.ok());
    EXPECT_EQ(seq->frame_count, 6);
    AttachStereoOptions o;
    o.right_video_path = f.files.right_video_path;
    EXPECT_TRUE(AttachStereoFromFiles(**store, f.sequence_id, o).ok());
  }
  // This build refuses a v7 file and leaves it alone (as a v2 build refuses a v3 one).
  RawExec(f.project, "PRAGMA journal_mode = DELETE; PRAGMA user_version = 7;");
  auto newer = ProjectStore::Open(f.project);
  ASSERT_FALSE(newer.ok());
  EXPECT_NE(newer.status().message().find("newer"), std::string::npos) << newer.status().message();
}

}  // namespace
}  // namespace twinlabel
