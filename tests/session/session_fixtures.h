#pragma once
// Projects the session tests open as the workstation does: a session on a synthetic project of
// tests/labelling/export_fixture.h, and a synthetic STEREO scene as a project (the right view attached as
// `twinlabel synth --preset stereo` does) with ground-truth keyframes at frames 0 and 6.
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "assets/synth_writer.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_setup.h"
#include "labelling/sequence_stereo.h"
#include "session/session.h"
#include "tests/labelling/export_fixture.h"
#include "tests/temp_cleanup.h"

namespace twinlabel::testing {

// Closes the fixture's store and opens its project as a session (null, with a test failure, when it cannot).
inline std::unique_ptr<Session> OpenSynth(SynthProject& p) {
  const std::string path = p.store->path();
  p.store.reset();
  auto session = Session::Open(path);
  EXPECT_TRUE(session.ok()) << session.status().message();
  return session.ok() ? std::move(session).value() : nullptr;
}

struct StereoProject {
  std::filesystem::path dir;
  std::string path;
  PoseTrack gt;
  PatientTwin twin;
};

struct StereoProjectOptions {
  int frames = 12;
  int width = 640, height = 512;  // 0: the generator's default size
  uint32_t seed = 4;
  bool attach = true;             // false: a mono project of the same scene
};

inline StereoProject MakeStereoProject(const std::string& name, const StereoProjectOptions& o = {}) {
  StereoProject p;
  p.dir = std::filesystem::temp_directory_path() / ("twinlabel_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p.dir);
  RemoveAtExit(p.dir);
  SynthSceneOptions so;
  so.preset = SynthPreset::kStereo;
  so.num_frames = o.frames;
  if (o.width > 0) so.width = o.width;
  if (o.height > 0) so.height = o.height;
  so.seed = o.seed;
  const SynthScene scene = MakeSynthScene(so);
  auto written = WriteSynthScene((p.dir / "scene").string(), scene);
  if (!written.ok()) throw std::runtime_error(written.status().message());
  p.path = (p.dir / "project.twinlabel").string();
  auto store = ProjectStore::Create(p.path);
  if (!store.ok()) throw std::runtime_error(store.status().message());
  AddSequenceOptions add;
  add.video_path = written->video_path;
  add.calibration_path = written->calibration_path;
  add.twin_path = written->twin_path;
  auto seq = AddSequenceFromFiles(**store, add);
  if (!seq.ok()) throw std::runtime_error(seq.status().message());
  if (o.attach) {
    AttachStereoOptions stereo;
    stereo.right_video_path = written->right_video_path;
    auto attached = AttachStereoFromFiles(**store, seq->sequence.id, stereo);
    if (!attached.ok()) throw std::runtime_error(attached.status().message());
  }
  p.gt = scene.GroundTruth();
  KeyframeImportOptions kio;
  kio.frames = {0, 6};
  auto imported = ImportKeyframesFromTrack(**store, seq->sequence, p.gt, kio, "gt");
  if (!imported.ok()) throw std::runtime_error(imported.status().message());
  p.twin = scene.kidney.twin;
  return p;
}

}  // namespace twinlabel::testing
