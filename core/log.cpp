#include "core/log.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace twinlabel {
namespace {

constexpr const char* kLoggerName = "twinlabel";
constexpr const char* kLevelEnv = "TWINLABEL_LOG";

std::shared_ptr<spdlog::logger> CreateLogger() {
  std::shared_ptr<spdlog::logger> logger = spdlog::get(kLoggerName);
  if (!logger) {
    logger = std::make_shared<spdlog::logger>(kLoggerName, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    spdlog::register_logger(logger);
  }
  const auto level = LogLevelFromEnvironment();
  logger->set_level(level.ok() ? *level : spdlog::level::info);
  if (!level.ok()) logger->warn("{}; using info", level.status().message());
  return logger;
}

}  // namespace

std::shared_ptr<spdlog::logger> LogPtr() {
  static const std::shared_ptr<spdlog::logger> logger = CreateLogger();
  return logger;
}

spdlog::logger& Log() { return *LogPtr(); }

StatusOr<spdlog::level::level_enum> ParseLogLevel(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (n == "trace") return spdlog::level::trace;
  if (n == "debug") return spdlog::level::debug;
  if (n == "info") return spdlog::level::info;
  if (n == "warn" || n == "warning") return spdlog::level::warn;
  if (n == "error" || n == "err") return spdlog::level::err;
  if (n == "critical") return spdlog::level::critical;
  if (n == "off") return spdlog::level::off;
  return Status::Error("unknown log level '" + name + "' (use trace, debug, info, warn, error, critical or off)");
}

void SetLogLevel(spdlog::level::level_enum level) { Log().set_level(level); }

Status SetLogLevel(const std::string& name) {
  const auto level = ParseLogLevel(name);
  if (!level.ok()) return level.status();
  SetLogLevel(*level);
  return Status::Ok();
}

spdlog::level::level_enum LogLevel() { return Log().level(); }

StatusOr<spdlog::level::level_enum> LogLevelFromEnvironment() {
  const char* env = std::getenv(kLevelEnv);
  if (env == nullptr || *env == '\0') return spdlog::level::info;
  const auto level = ParseLogLevel(env);
  if (!level.ok()) return level.status().WithContext(kLevelEnv);
  return level;
}

}  // namespace twinlabel
