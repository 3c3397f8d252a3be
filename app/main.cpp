// twinlabel: one executable, a table of commands (COLMAP style). The GUI is one command among others.
#include <iostream>
#include <vector>

#include "app/command.h"

namespace twinlabel::app {
namespace {

const CommandEntry kCommands[] = {
#ifdef TWINLABEL_HAVE_GUI
    {"gui", "Open the workstation, optionally on a project", SetupGui},
#endif
    {"info", "Describe a video, mesh, twin, calibration or project", SetupInfo},
    {"frame", "Write exactly decoded frame N of a video as PNG", SetupFrame},
    {"synth", "Make a synthetic scene with exact ground truth", SetupSynth},
    {"new", "Create a project, or add a sequence to one", SetupNew},
    {"calib", "Replace a sequence's calibration (calib set)", SetupCalib},
    {"relink", "Point a sequence at its moved video, calibration or twin", SetupRelink},
    {"twin", "Guess an editable twin description from meshes (twin init)", SetupTwin},
    {"keyframes", "Manage keyframes (import from pose-track JSON)", SetupKeyframes},
    {"contours", "Observed contours of frames (add, list, delete)", SetupContours},
    {"evaluate", "Per-sequence pose and contour errors against the labels and observed contours", SetupEvaluate},
    {"track", "Propagate keyframe poses to every frame", SetupTrack},
    {"check", "Run anomaly detection and store the flags", SetupCheck},
    {"review", "List anomaly flags, or accept / fix / exclude / re-open them", SetupReview},
    {"propose", "Propose keyframes (learned / tracked pose -> contour snap -> verification), pending review",
     SetupPropose},
    {"proposals", "List pending keyframe proposals, or accept / reject them", SetupProposals},
    {"poses", "Export poses as pose-track JSON; merge track shard files", SetupPoses},
    {"export", "Export a labelled dataset (regression, BOP, CSV)", SetupExport},
    {"render", "Render an AR review video", SetupRender},
    {"register", "Registrations: icp, global, canonical, align, stereo, landmarks, learned, snap, contours", SetupRegister},
    {"batch", "Run one step (track, check, export, render) over many projects, resumably", SetupBatch},
    {"calibrate", "Calibrate a camera or stereo rig from board images or video", SetupCalibrate},
    {"train", "Train the image -> pose network on labelled projects, with held-out patients (Table 1)", SetupTrain},
};

int Main(int argc, char** argv) {
  CLI::App app{"twinlabel: label surgical video with the 3D pose of a patient twin"};
  app.set_version_flag("--version", "twinlabel 0.1.0");
  app.require_subcommand(0, 1);
  std::vector<Runner> runners(std::size(kCommands));
  std::vector<CLI::App*> subs;
  for (size_t i = 0; i < std::size(kCommands); ++i) {
    CLI::App* sub = app.add_subcommand(kCommands[i].name, kCommands[i].summary);
    kCommands[i].setup(*sub, runners[i]);
    subs.push_back(sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  for (size_t i = 0; i < subs.size(); ++i) {
    if (!subs[i]->parsed()) continue;
    if (!runners[i]) return NotImplemented(kCommands[i].name);
    try {
      return runners[i]();
    } catch (const std::exception& e) {
      return Fail(std::string("internal error: ") + e.what());
    }
  }
  // No command: open the workstation when it is built, else show the help.
  for (size_t i = 0; i < subs.size(); ++i)
    if (std::string(kCommands[i].name) == "gui" && runners[i]) return runners[i]();
  std::cout << app.help() << std::flush;
  return kExitOk;
}

}  // namespace
}  // namespace twinlabel::app

int main(int argc, char** argv) { return twinlabel::app::Main(argc, argv); }
