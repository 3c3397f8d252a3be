#include "ui/input_script.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>

namespace twinlabel::ui {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

InputEvent Key(int code, int action, int mods) { return {InputEvent::Kind::kKey, code, 0, action, mods}; }
InputEvent Button(int button, int action, int mods) { return {InputEvent::Kind::kMouseButton, button, 0, action, mods}; }
InputEvent Move(double x, double y) { return {InputEvent::Kind::kMousePos, 0, 0, 0, 0, x, y}; }

struct Modifiers {
  std::vector<int> keys;  // GLFW key codes held
  int mods = 0;           // GLFW_MOD_* bits
  bool Add(const std::string& name) {
    if (name == "ctrl" || name == "control") return Hold(GLFW_KEY_LEFT_CONTROL, GLFW_MOD_CONTROL);
    if (name == "shift") return Hold(GLFW_KEY_LEFT_SHIFT, GLFW_MOD_SHIFT);
    if (name == "alt") return Hold(GLFW_KEY_LEFT_ALT, GLFW_MOD_ALT);
    return false;
  }
  bool Hold(int key, int bit) {
    if (!(mods & bit)) keys.push_back(key);
    mods |= bit;
    return true;
  }
  void Press(std::vector<InputEvent>& out) const {
    int m = 0;
    for (size_t i = 0; i < keys.size(); ++i) {
      m |= keys[i] == GLFW_KEY_LEFT_CONTROL ? GLFW_MOD_CONTROL : keys[i] == GLFW_KEY_LEFT_SHIFT ? GLFW_MOD_SHIFT : GLFW_MOD_ALT;
      out.push_back(Key(keys[i], GLFW_PRESS, m));
    }
  }
  void Release(std::vector<InputEvent>& out) const {
    for (auto it = keys.rbegin(); it != keys.rend(); ++it) out.push_back(Key(*it, GLFW_RELEASE, 0));
  }
};

int ButtonFromName(const std::string& name) {
  if (name == "left") return GLFW_MOUSE_BUTTON_LEFT;
  if (name == "right") return GLFW_MOUSE_BUTTON_RIGHT;
  if (name == "middle") return GLFW_MOUSE_BUTTON_MIDDLE;
  return -1;
}

Status LineError(int line, const std::string& what) {
  return Status::Error("script line " + std::to_string(line) + ": " + what);
}

// Parses "X Y" numbers from the stream; false when they are missing.
bool ReadNumbers(std::istringstream& in, std::vector<double>& out, int count) {
  for (int i = 0; i < count; ++i) {
    double v = 0;
    if (!(in >> v)) return false;
    out.push_back(v);
  }
  return true;
}

}  // namespace

int KeyCodeFromName(const std::string& raw) {
  const std::string name = Lower(raw);
  if (name.size() == 1 && name[0] >= 'a' && name[0] <= 'z') return GLFW_KEY_A + (name[0] - 'a');
  if (name.size() == 1 && name[0] >= '0' && name[0] <= '9') return GLFW_KEY_0 + (name[0] - '0');
  if (name.size() >= 2 && name[0] == 'f' && std::all_of(name.begin() + 1, name.end(), ::isdigit)) {
    const int n = std::stoi(name.substr(1));
    if (n >= 1 && n <= 12) return GLFW_KEY_F1 + n - 1;
  }
  if (name.size() == 4 && name.rfind("kp_", 0) == 0 && std::isdigit(static_cast<unsigned char>(name[3])))
    return GLFW_KEY_KP_0 + (name[3] - '0');
  static const std::map<std::string, int> kNames = {
      {"space", GLFW_KEY_SPACE},       {"return", GLFW_KEY_ENTER},       {"enter", GLFW_KEY_ENTER},
      {"escape", GLFW_KEY_ESCAPE},     {"tab", GLFW_KEY_TAB},            {"backspace", GLFW_KEY_BACKSPACE},
      {"delete", GLFW_KEY_DELETE},     {"left", GLFW_KEY_LEFT},          {"right", GLFW_KEY_RIGHT},
      {"up", GLFW_KEY_UP},             {"down", GLFW_KEY_DOWN},          {"home", GLFW_KEY_HOME},
      {"end", GLFW_KEY_END},           {"pageup", GLFW_KEY_PAGE_UP},     {"pagedown", GLFW_KEY_PAGE_DOWN},
      {"kp_decimal", GLFW_KEY_KP_DECIMAL}};
  const auto it = kNames.find(name);
  return it == kNames.end() ? -1 : it->second;
}

StatusOr<std::vector<ScriptCommand>> ParseInputScript(const std::string& text) {
  std::vector<ScriptCommand> commands;
  std::istringstream lines(text);
  std::string raw;
  int line_no = 0;
  while (std::getline(lines, raw)) {
    ++line_no;
    const std::string line = raw.substr(0, raw.find('#'));
    std::istringstream in(line);
    std::string verb;
    if (!(in >> verb)) continue;
    verb = Lower(verb);
    ScriptCommand c;
    c.line = line_no;
    c.text = line;
    std::vector<double> v;
    if (verb == "key") {
      std::string spec;
      if (!(in >> spec)) return LineError(line_no, "key needs a key, e.g. 'key ctrl+z'");
      Modifiers m;
      std::string rest = Lower(spec);
      size_t plus;
      while ((plus = rest.find('+')) != std::string::npos && plus + 1 < rest.size()) {
        if (!m.Add(rest.substr(0, plus))) return LineError(line_no, "unknown modifier '" + rest.substr(0, plus) + "'");
        rest = rest.substr(plus + 1);
      }
      const int code = KeyCodeFromName(rest);
      if (code < 0) return LineError(line_no, "unknown key '" + rest + "'");
      m.Press(c.events);
      c.events.push_back(Key(code, GLFW_PRESS, m.mods));
      c.events.push_back(Key(code, GLFW_RELEASE, m.mods));
      m.Release(c.events);
    } else if (verb == "type") {
      std::string rest;
      std::getline(in, rest);
      const size_t start = rest.find_first_not_of(' ');
      if (start == std::string::npos) return LineError(line_no, "type needs text");
      for (char ch : rest.substr(start)) c.events.push_back({InputEvent::Kind::kChar, static_cast<unsigned char>(ch)});
    } else if (verb == "move") {
      if (!ReadNumbers(in, v, 2)) return LineError(line_no, "move needs X Y");
      c.events.push_back(Move(v[0], v[1]));
    } else if (verb == "click") {
      if (!ReadNumbers(in, v, 2)) return LineError(line_no, "click needs X Y [left|right|middle]");
      std::string b = "left";
      in >> b;
      const int button = ButtonFromName(Lower(b));
      if (button < 0) return LineError(line_no, "unknown button '" + b + "'");
      c.events = {Move(v[0], v[1]), Button(button, GLFW_PRESS, 0), Button(button, GLFW_RELEASE, 0)};
    } else if (verb == "press" || verb == "release") {
      if (!ReadNumbers(in, v, 2)) return LineError(line_no, verb + " needs X Y [left|right|middle]");
      std::string b = "left";
      in >> b;
      const int button = ButtonFromName(Lower(b));
      if (button < 0) return LineError(line_no, "unknown button '" + b + "'");
      c.events = {Move(v[0], v[1]), Button(button, verb == "press" ? GLFW_PRESS : GLFW_RELEASE, 0)};
    } else if (verb == "drag") {
      if (!ReadNumbers(in, v, 4)) return LineError(line_no, "drag needs X0 Y0 X1 Y1 [button] [ctrl] [shift]");
      int button = GLFW_MOUSE_BUTTON_LEFT;
      Modifiers m;
      std::string word;
      while (in >> word) {
        word = Lower(word);
        if (ButtonFromName(word) >= 0) button = ButtonFromName(word);
        else if (!m.Add(word)) return LineError(line_no, "unknown drag option '" + word + "'");
      }
      m.Press(c.events);
      c.events.push_back(Move(v[0], v[1]));
      c.events.push_back(Button(button, GLFW_PRESS, m.mods));
      constexpr int kSteps = 12;
      for (int i = 1; i <= kSteps; ++i) {
        const double t = static_cast<double>(i) / kSteps;
        c.events.push_back(Move(v[0] + t * (v[2] - v[0]), v[1] + t * (v[3] - v[1])));
      }
      c.events.push_back(Button(button, GLFW_RELEASE, m.mods));
      m.Release(c.events);
    } else if (verb == "scroll") {
      if (!ReadNumbers(in, v, 1)) return LineError(line_no, "scroll needs DY");
      c.events.push_back({InputEvent::Kind::kScroll, 0, 0, 0, 0, 0.0, v[0]});
    } else if (verb == "wait") {
      std::string what;
      if (!(in >> what)) return LineError(line_no, "wait needs a frame count or 'jobs'");
      if (Lower(what) == "jobs") {
        c.kind = ScriptCommand::Kind::kWaitJobs;
      } else {
        c.kind = ScriptCommand::Kind::kWaitFrames;
        try {
          size_t used = 0;
          c.frames = std::stoi(what, &used);
          if (used != what.size() || c.frames < 0) throw std::invalid_argument(what);
        } catch (const std::exception&) {
          return LineError(line_no, "wait needs a frame count or 'jobs', not '" + what + "'");
        }
      }
    } else if (verb == "quit") {
      c.kind = ScriptCommand::Kind::kQuit;
    } else {
      return LineError(line_no, "unknown command '" + verb + "'");
    }
    std::string extra;
    if (c.kind != ScriptCommand::Kind::kEvents && (in >> extra))
      return LineError(line_no, "unexpected '" + extra + "'");
    commands.push_back(std::move(c));
  }
  return commands;
}

StatusOr<std::vector<ScriptCommand>> LoadInputScript(const std::string& path) {
  std::ifstream file(path);
  if (!file) return Status::Error("cannot read the input script " + path);
  std::stringstream buffer;
  buffer << file.rdbuf();
  auto parsed = ParseInputScript(buffer.str());
  if (!parsed.ok()) return parsed.status().WithContext(path);
  return parsed;
}

std::vector<InputEvent> ScriptPlayer::Next(bool queue_empty, bool jobs_busy) {
  if (done_ || !queue_empty) return {};
  while (next_ < commands_.size()) {
    const ScriptCommand& c = commands_[next_];
    switch (c.kind) {
      case ScriptCommand::Kind::kEvents:
        ++next_;
        waited_ = 0;
        return c.events;
      case ScriptCommand::Kind::kWaitFrames:
        if (waited_ < c.frames) {
          ++waited_;
          return {};
        }
        break;
      case ScriptCommand::Kind::kWaitJobs:
        // One frame first, so that a job started by the last key has been launched.
        if (waited_ < 1 || jobs_busy) {
          ++waited_;
          return {};
        }
        break;
      case ScriptCommand::Kind::kQuit:
        next_ = commands_.size();
        continue;
    }
    ++next_;
    waited_ = 0;
  }
  done_ = true;
  return {};
}

std::string ScriptPlayer::current() const {
  const size_t i = std::min(next_, commands_.size());
  if (commands_.empty()) return "(empty script)";
  const ScriptCommand& c = commands_[i == commands_.size() ? i - 1 : i];
  return "line " + std::to_string(c.line) + ": " + c.text;
}

}  // namespace twinlabel::ui
