#pragma once
// A small synthetic project for export, render and check tests: a 24-frame scene from the synthetic generator,
// added as a sequence, with ground-truth keyframes every `keyframe_every` frames and (unless keyframes_only) GT
// per-frame poses as "fused".
#include <unistd.h>

#include <filesystem>
#include <string>

#include "assets/pose_track.h"
#include "assets/synth_writer.h"
#include "labelling/pose_exchange.h"
#include "labelling/project_setup.h"
#include "labelling/project_store.h"
#include "tests/temp_cleanup.h"

namespace twinlabel::testing {

struct SynthProject {
  std::filesystem::path dir;
  std::unique_ptr<ProjectStore> store;
  SequenceRecord sequence;
  PoseTrack gt;
};

inline SynthProject MakeSynthProject(const std::string& name, int frames = 24, int width = 160, int height = 128,
                                     int keyframe_every = 6, bool keyframes_only = false) {
  SynthProject p;
  p.dir = std::filesystem::temp_directory_path() / ("twinlabel_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p.dir);
  RemoveAtExit(p.dir);
  SynthSceneOptions so;
  so.num_frames = frames;
  so.width = width;
  so.height = height;
  so.seed = 3;
  const SynthScene scene = MakeSynthScene(so);
  auto written = WriteSynthScene((p.dir / "scene").string(), scene);
  if (!written.ok()) throw std::runtime_error(written.status().message());
  auto store = ProjectStore::Create((p.dir / "project.twinlabel").string());
  if (!store.ok()) throw std::runtime_error(store.status().message());
  p.store = std::move(*store);
  AddSequenceOptions add;
  add.video_path = written->video_path;
  add.calibration_path = written->calibration_path;
  add.twin_path = written->twin_path;
  add.patient_id = "P1";
  auto seq = AddSequenceFromFiles(*p.store, add);
  if (!seq.ok()) throw std::runtime_error(seq.status().message());
  p.sequence = seq->sequence;
  p.gt = scene.GroundTruth();
  KeyframeImportOptions kio;
  for (int f = 0; f < frames; f += keyframe_every) kio.frames.push_back(f);
  auto imported = ImportKeyframesFromTrack(*p.store, p.sequence, p.gt, kio, "gt");
  if (!imported.ok()) throw std::runtime_error(imported.status().message());
  if (keyframes_only) return p;
  std::vector<FramePose> poses;
  for (const PoseTrackFrame& f : p.gt.frames) {
    FramePose fp;
    fp.frame = f.index;
    fp.cam_from_twin = f.cam_from_twin;
    fp.source = PoseSource::kFused;
    fp.quality.inliers = 100;
    poses.push_back(fp);
  }
  if (Status s = p.store->WriteFramePoses(p.sequence.id, poses); !s.ok()) throw std::runtime_error(s.message());
  return p;
}

}  // namespace twinlabel::testing
