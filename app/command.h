#pragma once
// The command table of the twinlabel executable. Each command lives in its own cmd_<name>.cpp and provides a
// Setup function that declares its options on a CLI11 subcommand and sets the runner called after parsing.
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "core/status.h"

namespace twinlabel::app {

// Exit codes of ../shared/CLI.md.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;

// Called after a successful parse; returns the exit code.
using Runner = std::function<int()>;
using SetupFn = void (*)(CLI::App& command, Runner& run);

struct CommandEntry {
  const char* name;
  const char* summary;
  SetupFn setup;
};

void SetupGui(CLI::App& command, Runner& run);
void SetupInfo(CLI::App& command, Runner& run);
void SetupFrame(CLI::App& command, Runner& run);
void SetupSynth(CLI::App& command, Runner& run);
void SetupNew(CLI::App& command, Runner& run);
void SetupKeyframes(CLI::App& command, Runner& run);
void SetupTrack(CLI::App& command, Runner& run);
void SetupCheck(CLI::App& command, Runner& run);
void SetupReview(CLI::App& command, Runner& run);
void SetupPropose(CLI::App& command, Runner& run);
void SetupProposals(CLI::App& command, Runner& run);
void SetupPoses(CLI::App& command, Runner& run);
void SetupExport(CLI::App& command, Runner& run);
void SetupRender(CLI::App& command, Runner& run);
void SetupRegister(CLI::App& command, Runner& run);
void SetupCalibrate(CLI::App& command, Runner& run);
void SetupCalib(CLI::App& command, Runner& run);
void SetupRelink(CLI::App& command, Runner& run);
void SetupTwin(CLI::App& command, Runner& run);
void SetupContours(CLI::App& command, Runner& run);
void SetupEvaluate(CLI::App& command, Runner& run);
void SetupBatch(CLI::App& command, Runner& run);
void SetupTrain(CLI::App& command, Runner& run);

// Prints "twinlabel: <message>" on stderr and returns kExitFailed.
int Fail(const std::string& message);
int Fail(const Status& status);
// Prints one JSON document on stdout (the only thing --json prints there).
void PrintJson(const nlohmann::json& doc);
// Prints a JSON object as indented "key: value" lines for people.
void PrintHuman(const nlohmann::json& doc);
// A runner for commands of later issues.
int NotImplemented(const std::string& command);

}  // namespace twinlabel::app
