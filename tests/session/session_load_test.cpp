// The session opens a sequence as every command does (LoadSequenceContext): in tolerant mode a missing video is
// one kVideo problem while the twin loads with the stored prototype_from_twin, the same transform that
// `register learned` takes from LoadSequenceContext; a relink through the session is stored and reloads the video.
#include "session/session.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "labelling/sequence_load.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// A synthetic project whose twin is registered to the prototype; its video moved to `moved` (returned).
struct MovedVideoProject {
  testing::SynthProject project;
  std::string path;
  fs::path moved;
  Rigid3 prototype_from_twin;
};

MovedVideoProject MakeMovedVideoProject(const std::string& name) {
  MovedVideoProject m{testing::MakeSynthProject(name, 8, 160, 128, 4), "", {}, {}};
  m.prototype_from_twin = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
                                 Eigen::Vector3d(12.0, -840.0, 35.0));
  EXPECT_TRUE(m.project.store->SetTwinPrototype(m.project.sequence.twin_id, m.prototype_from_twin).ok());
  const fs::path video = m.project.store->ResolvePath(m.project.sequence.video_path);
  m.moved = video.parent_path() / ("moved_" + video.filename().string());
  fs::rename(video, m.moved);
  m.path = m.project.store->path();
  return m;
}

TEST(SessionLoad, MissingVideoIsOneProblemAndTheTwinKeepsItsPrototypeTransform) {
  MovedVideoProject m = MakeMovedVideoProject("session_tolerant");
  ProjectStore& store = *m.project.store;
  const SequenceRecord& seq = m.project.sequence;
  // Strict, as the commands open it: refused, naming the stored path.
  StatusOr<SequenceContext> strict = LoadSequenceContext(store, seq, true);
  ASSERT_FALSE(strict.ok());
  EXPECT_NE(strict.status().message().find("relink"), std::string::npos) << strict.status().message();
  // Tolerant: the twin and camera load, the video is one problem.
  SequenceLoadOptions tolerant;
  tolerant.tolerant = true;
  StatusOr<SequenceLoad> load = LoadSequence(store, seq, tolerant);
  ASSERT_TRUE(load.ok()) << load.status().message();
  ASSERT_EQ(load->problems.size(), 1u);
  EXPECT_EQ(load->problems[0].kind, LoadProblem::Kind::kVideo);
  EXPECT_NE(load->problems[0].message.find("relink"), std::string::npos) << load->problems[0].message;
  EXPECT_TRUE(load->twin_loaded);
  EXPECT_EQ(load->context.video, nullptr);
  EXPECT_EQ(load->context.camera.width, 160);
  // What `register learned` reads (LoadSequenceContext without the video).
  StatusOr<SequenceContext> cli = LoadSequenceContext(store, seq, /*open_video=*/false);
  ASSERT_TRUE(cli.ok()) << cli.status().message();
  ASSERT_TRUE(cli->twin.prototype_from_twin.has_value());
  EXPECT_TRUE(cli->twin.prototype_from_twin->IsApprox(m.prototype_from_twin, 1e-12, 1e-9));

  m.project.store.reset();
  auto session = Session::Open(m.path);
  ASSERT_TRUE(session.ok()) << session.status().message();
  Session& s = **session;
  ASSERT_EQ(s.problems().size(), 1u);
  EXPECT_EQ(s.problems()[0].kind, LoadProblem::Kind::kVideo);
  EXPECT_EQ(s.video(), nullptr);
  ASSERT_NE(s.twin(), nullptr);
  ASSERT_TRUE(s.twin()->prototype_from_twin.has_value());
  EXPECT_TRUE(s.twin()->prototype_from_twin->IsApprox(*cli->twin.prototype_from_twin, 1e-12, 1e-12));
  EXPECT_EQ(s.twin()->structures.size(), cli->twin.structures.size());
}

TEST(SessionLoad, RelinkIsStoredAndLoadsTheVideoAsTheCommandsDo) {
  MovedVideoProject m = MakeMovedVideoProject("session_relink");
  m.project.store.reset();
  {
    auto session = Session::Open(m.path);
    ASSERT_TRUE(session.ok()) << session.status().message();
    Session& s = **session;
    ASSERT_EQ(s.problems().size(), 1u);
    ASSERT_TRUE(s.Relink(LoadProblem::Kind::kVideo, m.moved.string()).ok());
    EXPECT_TRUE(s.problems().empty());
    ASSERT_NE(s.video(), nullptr);
    EXPECT_EQ(s.video()->info().frame_count, 8);
    ASSERT_NE(s.twin(), nullptr);  // reloaded with the stored prototype transform
    ASSERT_TRUE(s.twin()->prototype_from_twin.has_value());
    EXPECT_TRUE(s.twin()->prototype_from_twin->IsApprox(m.prototype_from_twin, 1e-12, 1e-9));
    // A file that is not the sequence's video is refused and changes nothing.
    EXPECT_FALSE(s.Relink(LoadProblem::Kind::kVideo, m.path).ok());
    EXPECT_NE(s.video(), nullptr);
  }
  // Every command now opens the relinked video.
  auto store = ProjectStore::Open(m.path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  auto seq = (*store)->FindSequence("");
  ASSERT_TRUE(seq.ok()) << seq.status().message();
  StatusOr<SequenceContext> ctx = LoadSequenceContext(**store, *seq, true);
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  ASSERT_NE(ctx->video, nullptr);
  EXPECT_EQ(ctx->video->info().frame_count, 8);
  EXPECT_EQ(fs::weakly_canonical(store->get()->ResolvePath(seq->video_path)), fs::weakly_canonical(m.moved));
}

}  // namespace
}  // namespace twinlabel
