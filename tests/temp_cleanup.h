#pragma once
// Folders a test process made under the temp directory, removed when the process exits (ctest runs each test in a
// process of its own): fixtures that return a project by value cannot tie its folder to a scope, and left behind
// they piled up by the hundred (each a rendered scene). TWINLABEL_KEEP_TEST_DIRS=1 keeps them for a look.
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

namespace twinlabel::testing {

inline void RemoveAtExit(const std::filesystem::path& dir) {
  struct Registry {
    std::mutex mutex;
    std::vector<std::filesystem::path> dirs;
    ~Registry() {
      if (std::getenv("TWINLABEL_KEEP_TEST_DIRS") != nullptr) return;
      for (const std::filesystem::path& d : dirs) {
        std::error_code ignored;
        std::filesystem::remove_all(d, ignored);
      }
    }
  };
  static Registry registry;
  std::lock_guard<std::mutex> lock(registry.mutex);
  registry.dirs.push_back(dir);
}

}  // namespace twinlabel::testing
