// `twinlabel batch` (issue 23): one step over many projects, resumable through its state journal, a summary, a
// non-zero exit naming each failed project, and a kill -9 in the middle that loses nothing and redoes nothing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "labelling/project_store.h"
#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;

class Batch : public ::testing::Test {
 protected:
  CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, scratch_.path()); }
  // Projects archive/pNN/project.twinlabel and a manifest listing them (relative paths, a comment, a blank line).
  std::string MakeArchive(int count, int frames) {
    std::ofstream manifest(scratch_.File("manifest.txt"));
    manifest << "# the archive\n\n";
    for (int i = 1; i <= count; ++i) {
      const std::string dir = "archive/p" + std::to_string(i);
      const CliResult r = Run("synth --out '" + scratch_.File(dir) + "' --frames " + std::to_string(frames) +
                              " --size 256x192 --keyframe-every 20 --seed " + std::to_string(i));
      EXPECT_EQ(r.code, 0) << r.err;
      manifest << dir << "/project.twinlabel\n";
      projects_.push_back(scratch_.File(dir + "/project.twinlabel"));
    }
    return scratch_.File("manifest.txt");
  }
  static int64_t LastAudit(const std::string& project) {
    auto store = ProjectStore::Open(project, OpenMode::kReadOnly);
    return store.ok() ? (*store)->LastAuditId().value() : -1;
  }
  // The project's tracking is complete: a track run finds every task up to date.
  void ExpectTracked(const std::string& project) {
    const CliResult r = Run("track '" + project + "' --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["tasks_up_to_date"], doc["tasks"]) << project;
  }
  static std::map<std::string, std::string> States(const nlohmann::json& doc) {
    std::map<std::string, std::string> out;
    for (const nlohmann::json& p : doc["project_list"]) out[p["label"]] = p["state"];
    return out;
  }

  testing::TestDir scratch_{"batch"};
  std::vector<std::string> projects_;
};

TEST_F(Batch, StepsRunOverTheManifestAndSkipWhatIsUpToDate) {
  const std::string manifest = MakeArchive(2, 40);
  const CliResult track = Run("batch '" + manifest + "' --step track --jobs 2 --json");
  ASSERT_EQ(track.code, 0) << track.err;
  nlohmann::json doc = nlohmann::json::parse(track.out);
  EXPECT_EQ(doc["done"], 2);
  for (const nlohmann::json& p : doc["project_list"]) EXPECT_GT(p["detail"]["frames_written"].get<int>(), 20);
  for (const std::string& p : projects_) ExpectTracked(p);

  // Nothing changed: every project is up to date, and none is opened for writing.
  const int64_t audit = LastAudit(projects_[0]);
  doc = nlohmann::json::parse(Run("batch '" + manifest + "' --step track --json").out);
  EXPECT_EQ(doc["up_to_date"], 2);
  EXPECT_EQ(LastAudit(projects_[0]), audit);

  // A changed project (a keyframe moved) is the only one run again.
  const std::string keys = scratch_.File("keys.json");
  ASSERT_EQ(Run("poses export '" + projects_[1] + "' --out '" + keys + "' --which keyframes").code, 0);
  ASSERT_EQ(Run("keyframes import '" + projects_[1] + "' --poses '" + keys + "' --frames 20").code, 0);
  doc = nlohmann::json::parse(Run("batch '" + manifest + "' --step track --json").out);
  EXPECT_EQ(States(doc), (std::map<std::string, std::string>{{"archive_p1_project", "up_to_date"},
                                                             {"archive_p2_project", "done"}}));

  // check, then export into one folder per project; the text summary is a table naming each project.
  const CliResult check = Run("batch '" + manifest + "' --step check");
  ASSERT_EQ(check.code, 0) << check.err;
  EXPECT_NE(check.out.find("archive_p1_project  done"), std::string::npos) << check.out;
  const CliResult exported = Run("batch '" + manifest + "' --step export --format csv --out '" +
                                 scratch_.File("out") + "' --json");
  ASSERT_EQ(exported.code, 0) << exported.err;
  EXPECT_EQ(nlohmann::json::parse(exported.out)["done"], 2);
  EXPECT_TRUE(fs::is_directory(scratch_.File("out/archive_p2_project")));
  // A removed output is made again even though the project did not change.
  fs::remove_all(scratch_.File("out/archive_p2_project"));
  doc = nlohmann::json::parse(
      Run("batch '" + manifest + "' --step export --format csv --out '" + scratch_.File("out") + "' --json").out);
  EXPECT_EQ(States(doc), (std::map<std::string, std::string>{{"archive_p1_project", "up_to_date"},
                                                             {"archive_p2_project", "done"}}));
  // Usage errors.
  EXPECT_EQ(Run("batch '" + manifest + "' --step export").code, 2);
  EXPECT_EQ(Run("batch '" + manifest + "' --step dance").code, 2);
}

TEST_F(Batch, FailedProjectsAreNamedAndTheOthersStillRun) {
  const std::string manifest = MakeArchive(1, 30);
  std::ofstream(manifest, std::ios::app) << "archive/missing/project.twinlabel\n";
  std::ofstream(scratch_.File("archive/broken.twinlabel")) << "not a project";
  std::ofstream(manifest, std::ios::app) << "archive/broken.twinlabel\n";
  const CliResult r = Run("batch '" + manifest + "' --step track --jobs 2");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("archive/missing/project.twinlabel failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("archive/broken.twinlabel failed"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("1 done, 0 up to date, 2 failed"), std::string::npos) << r.out;
  ExpectTracked(projects_[0]);
}

TEST_F(Batch, KillNineMidBatchThenRerunLosesAndRedoesNothing) {
  const std::string manifest = MakeArchive(3, 60);
  const std::string state = manifest + ".batch-state";
  const std::string pid_file = scratch_.File("batch.pid");
  // The batch in the background; its pid through the shell.
  const std::string cmd = "sh -c '" + std::string(TWINLABEL_EXE) + " batch " + manifest +
                          " --step track --jobs 1 >/dev/null 2>&1 & echo $! > " + pid_file + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  auto lines = [&] {
    std::ifstream in(state);
    int n = 0;
    for (std::string l; std::getline(in, l);) ++n;
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (lines() < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // into the next project's tracking
  pid_t pid = 0;
  std::ifstream(pid_file) >> pid;
  ASSERT_GT(pid, 0);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the child dies with it (PR_SET_PDEATHSIG)
  const int finished = lines();
  ASSERT_GE(finished, 1);
  ASSERT_LT(finished, 3) << "the kill came after the batch ended; the test did not interrupt anything";
  std::vector<int64_t> audit;
  for (const std::string& p : projects_) audit.push_back(LastAudit(p));

  const CliResult rerun = Run("batch '" + manifest + "' --step track --json");
  ASSERT_EQ(rerun.code, 0) << rerun.err;
  const nlohmann::json doc = nlohmann::json::parse(rerun.out);
  EXPECT_EQ(doc["up_to_date"], finished) << "finished projects are not redone";
  EXPECT_EQ(doc["done"].get<int>(), 3 - finished);
  for (size_t i = 0; i < static_cast<size_t>(finished); ++i) EXPECT_EQ(LastAudit(projects_[i]), audit[i]);
  for (const std::string& p : projects_) {
    ExpectTracked(p);
    auto store = ProjectStore::Open(p, OpenMode::kReadOnly);
    ASSERT_TRUE(store.ok());
    EXPECT_GT((*store)->CountFramePoses(1).value(), 40) << p;
  }
}

}  // namespace
}  // namespace twinlabel
