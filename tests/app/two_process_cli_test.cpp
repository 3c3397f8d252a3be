// Two processes on one project (issue 12): this test process holds the project open as the GUI does (a
// ProjectStore, the connection Session uses) while the real `twinlabel track` executable writes to it.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include <chrono>
#include <future>
#include <string>

#include "labelling/project_store.h"
#include "tests/app/cli_test_util.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

using testing::CliResult;

class TwoProcesses : public ::testing::Test {
 protected:
  void SetUp() override {
    const CliResult synth = Run("synth --out '" + scratch_.File("scene") +
                                "' --frames 24 --size 128x96 --keyframe-every 12 --threads 1");
    ASSERT_EQ(synth.code, 0) << synth.err;
    project_ = scratch_.File("scene/project.twinlabel");
  }
  CliResult Run(const std::string& args) const { return testing::RunTwinlabel(args, scratch_.path()); }
  int64_t FirstSequence(ProjectStore& store) {
    auto sequences = store.ListSequences();
    EXPECT_TRUE(sequences.ok() && !sequences->empty());
    return sequences.ok() && !sequences->empty() ? sequences->front().id : 0;
  }

  testing::TestDir scratch_{"two_process"};
  std::string project_;
};

TEST_F(TwoProcesses, TrackBesideAnOpenProjectIsSeenAndNothingIsLost) {
  auto gui = ProjectStore::Open(project_);
  ASSERT_TRUE(gui.ok()) << gui.status().message();
  const int64_t sequence = FirstSequence(**gui);
  auto before = (*gui)->ReadFramePoses(sequence);
  ASSERT_TRUE(before.ok());
  auto changed = (*gui)->ChangedElsewhere();
  ASSERT_TRUE(changed.ok());
  EXPECT_FALSE(*changed);

  // The GUI keeps writing (ui state, as it does on every frame change) while the other process tracks.
  auto track = std::async(std::launch::async, [&] { return Run("track '" + project_ + "' --json"); });
  int gui_writes = 0;
  while (track.wait_for(std::chrono::milliseconds(30)) != std::future_status::ready) {
    ASSERT_TRUE((*gui)->SetUiState("frame", std::to_string(gui_writes)).ok()) << "GUI write " << gui_writes;
    ++gui_writes;
  }
  const CliResult tracked = track.get();
  ASSERT_EQ(tracked.code, 0) << tracked.err;
  const nlohmann::json doc = nlohmann::json::parse(tracked.out);
  const int64_t written = doc["frames_written"];
  EXPECT_GT(written, 0);
  EXPECT_GT(gui_writes, 0);

  // The GUI's connection notices the other process's commits once, then reads the new poses.
  changed = (*gui)->ChangedElsewhere();
  ASSERT_TRUE(changed.ok());
  EXPECT_TRUE(*changed);
  changed = (*gui)->ChangedElsewhere();
  ASSERT_TRUE(changed.ok());
  EXPECT_FALSE(*changed) << "only new commits count";
  ASSERT_TRUE((*gui)->SetUiState("frame", "own").ok());
  changed = (*gui)->ChangedElsewhere();
  ASSERT_TRUE(changed.ok());
  EXPECT_FALSE(*changed) << "the connection's own commits do not count";
  auto after = (*gui)->ReadFramePoses(sequence);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->size(), before->size() + static_cast<size_t>(written));
  auto ui = (*gui)->GetSetting("ui.frame");
  ASSERT_TRUE(ui.ok() && ui->has_value());
  EXPECT_EQ(**ui, "own");
  gui->reset();
  EXPECT_EQ(testing_util::IntegrityCheck(project_), "ok");
}

TEST_F(TwoProcesses, AWriterHoldingTheLockGivesABusyMessageNotCorruption) {
  // Another program holds the write lock (an open write transaction) for longer than the 5 s busy timeout.
  sqlite3* holder = nullptr;
  ASSERT_EQ(sqlite3_open(project_.c_str(), &holder), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(holder, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);

  const auto start = std::chrono::steady_clock::now();
  const CliResult busy = Run("track '" + project_ + "'");
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(busy.code, 0);
  EXPECT_NE(busy.err.find("locked by another program"), std::string::npos) << busy.err;
  EXPECT_GE(waited, 4.5) << "it should wait for the lock before giving up";

  // The GUI side gets the same message for its own edits.
  auto gui = ProjectStore::Open(project_);
  ASSERT_TRUE(gui.ok()) << gui.status().message();
  const Status refused = (*gui)->SetSetting("author", "someone");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("locked by another program"), std::string::npos) << refused.message();

  ASSERT_EQ(sqlite3_exec(holder, "ROLLBACK", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(holder);
  const CliResult later = Run("track '" + project_ + "' --json");
  ASSERT_EQ(later.code, 0) << later.err;
  EXPECT_GT(nlohmann::json::parse(later.out)["frames_written"].get<int64_t>(), 0);
  auto changed = (*gui)->ChangedElsewhere();
  ASSERT_TRUE(changed.ok());
  EXPECT_TRUE(*changed);
  ASSERT_TRUE((*gui)->SetSetting("author", "someone").ok());
  gui->reset();
  EXPECT_EQ(testing_util::IntegrityCheck(project_), "ok");
}

}  // namespace
}  // namespace twinlabel
