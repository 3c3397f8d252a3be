#pragma once
// Logging: one spdlog logger named "twinlabel" writing to stderr (stdout stays free for --json output). The level
// comes from the environment variable TWINLABEL_LOG (trace, debug, info, warn, error, critical, off; default
// info) when the logger is first used, or from SetLogLevel.
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "core/status.h"

namespace twinlabel {

// The "twinlabel" logger, created on first use (thread-safe).
spdlog::logger& Log();
std::shared_ptr<spdlog::logger> LogPtr();

// Parses a level name ("trace" ... "off", also "warning"), case-insensitive.
StatusOr<spdlog::level::level_enum> ParseLogLevel(const std::string& name);

void SetLogLevel(spdlog::level::level_enum level);
// Sets the level by name; an unknown name leaves the level unchanged and returns an error.
Status SetLogLevel(const std::string& name);
spdlog::level::level_enum LogLevel();
// The level TWINLABEL_LOG asks for now (info when unset); an unknown name is an error.
StatusOr<spdlog::level::level_enum> LogLevelFromEnvironment();

}  // namespace twinlabel
