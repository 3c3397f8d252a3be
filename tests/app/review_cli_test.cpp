// `twinlabel review` and the review counts of `twinlabel check` end to end (issue 19): list the flags, review them
// in one transaction (a bad id writes nothing, conflicting options are usage errors), and re-checks keep the
// reviews until the poses under a flag change.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

using testing::RunTwinlabel;
using testing::TestDir;

class ReviewCli : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = dir_.File("scene");
    auto synth = RunTwinlabel("synth --out '" + scene_ + "' --frames 30 --size 160x128 --seed 7 --keyframe-every 1 "
                              "--threads 1", dir_.path());
    ASSERT_EQ(synth.code, 0) << synth.err;
    project_ = "'" + scene_ + "/project.twinlabel'";
    // Two keyframes put behind the camera: flagged by the check.
    ASSERT_EQ(MoveKeyframes({10, 20}, -100.0), 0);
    auto check = RunTwinlabel("check " + project_ + " --json", dir_.path());
    ASSERT_EQ(check.code, 0) << check.err;
    const nlohmann::json flags = nlohmann::json::parse(check.out);
    ASSERT_TRUE(flags.is_array());
    ASSERT_GE(flags.size(), 2u);
    num_flags_ = flags.size();
  }

  // Re-imports the ground truth of `frames` as keyframes with the depth set to `z` mm; returns the exit code.
  int MoveKeyframes(const std::vector<int>& frames, double z) {
    std::ifstream in(scene_ + "/gt.json");
    nlohmann::json gt = nlohmann::json::parse(in);
    std::string list;
    for (auto& f : gt["frames"])
      for (int frame : frames)
        if (f["index"].get<int>() == frame) f["t"][2] = z;
    for (int frame : frames) list += (list.empty() ? "" : ",") + std::to_string(frame);
    const std::string path = dir_.File("moved.json");
    std::ofstream(path) << gt.dump();
    return RunTwinlabel("keyframes import " + project_ + " --poses '" + path + "' --frames " + list, dir_.path())
        .code;
  }

  nlohmann::json List() {
    auto r = RunTwinlabel("review " + project_ + " --json", dir_.path());
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  }

  TestDir dir_{"review_cli"};
  std::string scene_, project_;
  size_t num_flags_ = 0;
};

TEST_F(ReviewCli, ListsReviewsInOneTransactionAndReChecksKeepTheReviews) {
  const nlohmann::json listed = List();
  ASSERT_EQ(listed.at("count").get<size_t>(), num_flags_);
  EXPECT_EQ(listed.at("open").get<size_t>(), num_flags_);
  const nlohmann::json& first = listed.at("flags").front();
  for (const char* key : {"id", "sequence", "type", "first", "last", "severity", "review", "note", "author"})
    EXPECT_TRUE(first.contains(key)) << key;
  const int64_t id = first.at("id").get<int64_t>();
  auto text = RunTwinlabel("review " + project_, dir_.path());
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("#" + std::to_string(id)), std::string::npos) << text.out;

  // Usage errors (exit 2) and a bad id (exit 1) write nothing.
  for (const std::string& bad : {" --flag 1 --accept --exclude", " --flag 1", " --accept", " --flag x --accept",
                                 " --flag 1 --all-open --accept", " --note hello"}) {
    EXPECT_EQ(RunTwinlabel("review " + project_ + bad, dir_.path()).code, 2) << bad;
  }
  auto unknown = RunTwinlabel("review " + project_ + " --flag " + std::to_string(id) + ",99999 --accept",
                              dir_.path());
  EXPECT_EQ(unknown.code, 1);
  EXPECT_NE(unknown.err.find("99999"), std::string::npos) << unknown.err;
  EXPECT_EQ(List().at("open").get<size_t>(), num_flags_);

  // One flag excluded, then every open one accepted, with a note and an author.
  auto one = RunTwinlabel("review " + project_ + " --flag " + std::to_string(id) + " --exclude --note 'smoke'",
                          dir_.path());
  ASSERT_EQ(one.code, 0) << one.err;
  auto all = RunTwinlabel("review " + project_ + " --all-open --accept --note 'real motion' --author ann --json",
                          dir_.path());
  ASSERT_EQ(all.code, 0) << all.err;
  const nlohmann::json done = nlohmann::json::parse(all.out);
  EXPECT_EQ(done.at("state").get<std::string>(), "accepted");
  EXPECT_EQ(done.at("count").get<size_t>(), num_flags_ - 1);
  const nlohmann::json reviewed = List();
  for (const auto& f : reviewed.at("flags")) {
    if (f.at("id").get<int64_t>() == id) {
      EXPECT_EQ(f.at("review").get<std::string>(), "excluded");
      EXPECT_EQ(f.at("note").get<std::string>(), "smoke");
    } else {
      EXPECT_EQ(f.at("review").get<std::string>(), "accepted");
      EXPECT_EQ(f.at("note").get<std::string>(), "real motion");
      EXPECT_EQ(f.at("author").get<std::string>(), "ann");
    }
  }

  // Re-checks: no open flag comes back, and the counts say why.
  for (int round = 0; round < 2; ++round) {
    auto check = RunTwinlabel("check " + project_ + " --json", dir_.path());
    ASSERT_EQ(check.code, 0) << check.err;
    EXPECT_TRUE(nlohmann::json::parse(check.out).empty()) << check.out;
    EXPECT_NE(check.err.find("reviewed flags " + std::to_string(num_flags_) + " kept, 0 re-opened"),
              std::string::npos)
        << check.err;
    EXPECT_EQ(List().at("open").get<size_t>(), 0u);
    EXPECT_EQ(List().at("count").get<size_t>(), num_flags_);
  }

  // Moving keyframe 10 further re-opens the flags over frame 10 only, with the reason in the note.
  size_t over_10 = 0;
  const nlohmann::json before_move = List();
  for (const auto& f : before_move.at("flags"))
    over_10 += f.at("first").get<int>() <= 10 && f.at("last").get<int>() >= 10;
  ASSERT_GE(over_10, 1u);
  ASSERT_EQ(MoveKeyframes({10}, -120.0), 0);
  auto check = RunTwinlabel("check " + project_, dir_.path());
  ASSERT_EQ(check.code, 0) << check.err;
  EXPECT_NE(check.out.find("reviewed_reopened: " + std::to_string(over_10)), std::string::npos) << check.out;
  EXPECT_NE(check.out.find("re-opened: poses of frames"), std::string::npos) << check.out;
  size_t open = 0;
  const nlohmann::json after_move = List();
  for (const auto& f : after_move.at("flags")) {
    if (f.at("review").get<std::string>() != "open") continue;
    ++open;
    EXPECT_LE(f.at("first").get<int>(), 10);
    EXPECT_GE(f.at("last").get<int>(), 10);
    EXPECT_NE(f.at("note").get<std::string>().find("changed since the review"), std::string::npos);
  }
  EXPECT_EQ(open, over_10);
  // --reopen from the command line, then --all-open over it.
  auto reopen = RunTwinlabel("review " + project_ + " --flag " + std::to_string(id) + " --reopen --json", dir_.path());
  ASSERT_EQ(reopen.code, 0) << reopen.err;
  EXPECT_EQ(nlohmann::json::parse(reopen.out).at("flags").front().at("review").get<std::string>(), "open");
}

}  // namespace
}  // namespace twinlabel
