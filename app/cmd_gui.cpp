#include <cstdio>
#include <memory>

#include "app/command.h"
#include "ui/workstation.h"

namespace twinlabel::app {

void SetupGui(CLI::App& command, Runner& run) {
  auto options = std::make_shared<ui::WorkstationOptions>();
  auto size = std::make_shared<std::string>("1600x1000");
  command.add_option("PROJECT", options->project, "project file (.twinlabel) to open");
  command.add_option("--size", *size, "window size WxH (pixels)");
  command.add_option("--author", options->author, "author recorded in keyframes (default: the project's)");
  command.add_option("--frames", options->max_frames, "quit after N frames (tests, benchmarks)");
  command.add_option("--screenshot", options->screenshot_path, "save the last frame as PNG on exit");
  command.add_flag("--no-vsync{false}", options->vsync, "do not wait for vertical sync");
  command.add_flag("--hide-overlay{false}", options->show_overlay, "start with the twin overlay hidden");
  command.add_option("--script", options->script_path,
                     "play a script of input events (keys, clicks, drags, waits for frames or jobs; see "
                     "ui/input_script.h), then quit");
  command.add_option("--step-rate", options->stepping.rate_hz,
                     "frames per second stepped while an arrow key is held (default 15)");
  command.add_option("--step-delay", options->stepping.delay_s,
                     "seconds an arrow key is held before it repeats (default 0.25)");
  run = [options, size]() {
    if (!options->stepping.Check())
      return Fail("--step-rate must be in (0, 1000] frames per second and --step-delay at least 0 seconds");
    int w = 0, h = 0;
    if (std::sscanf(size->c_str(), "%dx%d", &w, &h) != 2 || w < 320 || h < 240)
      return Fail("--size must be WxH with at least 320x240, got " + *size);
    options->width = w;
    options->height = h;
    return ui::RunWorkstation(*options);
  };
}

}  // namespace twinlabel::app
