#include "assets/user_cache.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace twinlabel {

std::string UserCacheRoot() {
  namespace fs = std::filesystem;
  if (const char* dir = std::getenv("TWINLABEL_CACHE_DIR"); dir != nullptr && *dir != '\0') return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0')
    return (fs::path(xdg) / "twinlabel").string();
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0')
    return (fs::path(home) / ".cache" / "twinlabel").string();
  std::error_code ignored;
  return (fs::temp_directory_path(ignored) / "twinlabel-cache").string();
}

std::string UserCacheFile(const std::string& source_path, const std::string& folder, const std::string& suffix) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::path absolute = fs::absolute(source_path, error);
  if (error) absolute = source_path;
  const std::string key = absolute.lexically_normal().string();
  uint64_t hash = 1469598103934665603ull;  // FNV-1a, 64 bit
  for (unsigned char c : key) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return (fs::path(UserCacheRoot()) / folder / (absolute.filename().string() + "-" + hex + suffix)).string();
}

}  // namespace twinlabel
