#pragma once
// Helpers of the end-to-end CLI tests: run the built executable and capture what it printed, and a temp folder
// unique to the running test and process (ctest runs the tests of one suite in parallel processes, so a fixed
// folder name lets one test delete another's files).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace twinlabel::testing {

struct CliResult {
  int code = -1;  // exit status; -1 when the process did not exit normally
  std::string out;
  std::string err;
};

inline std::string SlurpFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A fresh folder named after the running test and this process, removed on destruction.
class TestDir {
 public:
  explicit TestDir(const std::string& tag) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "twinlabel_" + tag + "_" + std::to_string(::getpid());
    if (info != nullptr) name += std::string("_") + info->test_suite_name() + "_" + info->name();
    path_ = std::filesystem::temp_directory_path() / name;
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
    std::filesystem::create_directories(path_);
  }
  ~TestDir() {
    std::error_code ignored;
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all, ignored);
    std::filesystem::remove_all(path_, ignored);
  }
  TestDir(const TestDir&) = delete;
  TestDir& operator=(const TestDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// Runs `twinlabel ARGS` (arguments as one shell string; callers quote what needs it). stdout and stderr go to
// files in `scratch` and are read back.
inline CliResult RunTwinlabel(const std::string& args, const std::filesystem::path& scratch) {
  const std::filesystem::path out = scratch / ".cli_stdout", err = scratch / ".cli_stderr";
  const std::string cmd =
      std::string(TWINLABEL_EXE) + " " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = SlurpFile(out);
  r.err = SlurpFile(err);
  std::error_code ignored;
  std::filesystem::remove(out, ignored);
  std::filesystem::remove(err, ignored);
  return r;
}

}  // namespace twinlabel::testing
