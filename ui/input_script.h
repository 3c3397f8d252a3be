#pragma once
// Scripted input for GUI tests (`twinlabel gui PROJECT --script FILE`): a text file of input events that the
// workstation feeds into the same per-frame queue as the window's own events (ui/input_trickle.h), so a test does
// not depend on how fast frames are drawn. One command per line; '#' starts a comment; coordinates are window
// pixels (the GLFW cursor frame, top-left origin):
//   key SPEC                      press and release, SPEC = [ctrl+][shift+][alt+]NAME; NAME a letter, a digit,
//                                 F1-F12, Space, Return, Escape, Tab, BackSpace, Delete, Left, Right, Up, Down, Home,
//                                 End, PageUp, PageDown, KP_0-KP_9, KP_Decimal (case-insensitive)
//   type TEXT                     characters, as typed into a focused text field
//   move X Y                      cursor position
//   click X Y [left|right|middle] press and release at X Y
//   press X Y [left|right|middle] / release X Y [...]
//                                 a button down (up) at X Y: with `move` lines between them, a slow drag whose
//                                 every move is a frame of its own (a freehand stroke)
//   drag X0 Y0 X1 Y1 [left|right|middle] [ctrl] [shift]
//                                 press at X0 Y0, 12 moves to X1 Y1, release; modifiers held throughout
//   scroll DY                     wheel (positive: up / away)
//   wait N                        N frames after the queue has drained
//   wait jobs                     until every background job has finished and its follow-up has run (and a
//                                 registration started in Align > Register has shown its result)
//   quit                          ends the script (so does its end); the workstation then quits
// Every command waits for the queue to drain before it adds its events.
#include <string>
#include <vector>

#include "core/status.h"
#include "ui/input_trickle.h"

namespace twinlabel::ui {

struct ScriptCommand {
  enum class Kind { kEvents, kWaitFrames, kWaitJobs, kQuit };
  Kind kind = Kind::kEvents;
  std::vector<InputEvent> events;
  int frames = 0;
  int line = 0;      // 1-based line in the script
  std::string text;  // the line, for logs
};

// GLFW key code of a key name of the grammar above, or -1.
int KeyCodeFromName(const std::string& name);

// Parses a script; errors name the line and what is wrong.
StatusOr<std::vector<ScriptCommand>> ParseInputScript(const std::string& text);
StatusOr<std::vector<ScriptCommand>> LoadInputScript(const std::string& path);

// Plays a parsed script one frame at a time.
class ScriptPlayer {
 public:
  explicit ScriptPlayer(std::vector<ScriptCommand> commands) : commands_(std::move(commands)) {}
  // Called once per frame before the queue is delivered: queue_empty when no input is pending, jobs_busy while a
  // background job runs or its follow-up has not run. Returns the events to append to the queue.
  std::vector<InputEvent> Next(bool queue_empty, bool jobs_busy);
  // True once every command ran (or quit did) and the queue it fed has drained.
  bool done() const { return done_; }
  // The command being played (or the last one), for logs.
  std::string current() const;

 private:
  std::vector<ScriptCommand> commands_;
  size_t next_ = 0;
  int waited_ = 0;
  bool done_ = false;
};

}  // namespace twinlabel::ui
