#pragma once
// The labelling workstation window (GLFW + Dear ImGui 1.86 + OpenGL 3.3 core).
#include <string>

#include "ui/held_key_stepper.h"

namespace twinlabel::ui {

struct WorkstationOptions {
  std::string project;            // project to open (empty: start with the project panel)
  int width = 1600;               // window size (screen pixels)
  int height = 1000;
  std::string author;             // keyframe author (empty: the store's default)
  // Testing and benchmarks: quit after this many frames (0 = run until closed) and save the last frame as PNG.
  int max_frames = 0;
  std::string screenshot_path;
  bool vsync = true;
  // Start with the twin overlay hidden (tests compare screenshots with and without it).
  bool show_overlay = true;
  // Benchmarks: re-render the twin every frame even when nothing changed.
  bool force_overlay_render = false;
  // Benchmarks: draw the twin's coarse level of detail, as while it is dragged.
  bool force_coarse_overlay = false;
  // Benchmarks: where to write per-frame times (ms), one per line (empty: nowhere).
  std::string frame_times_path;
  // GUI tests: a script of input events fed through the window's input queue (ui/input_script.h); the window
  // quits when it has played. Empty: none.
  std::string script_path;
  // Frame stepping with a held left / right arrow: steps per second and the delay before repeating starts.
  HeldKeyStepOptions stepping;
};

// Runs the window until it is closed; returns a process exit code (1 when no window can be opened, 2 when the
// input script cannot be read or parsed).
int RunWorkstation(const WorkstationOptions& options);

}  // namespace twinlabel::ui
