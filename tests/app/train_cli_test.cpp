// `twinlabel train` end to end on tiny synthetic patients: a twin without prototype_from_twin, an unknown
// --holdout patient and missing trainer packages are refused with a message saying what to do; `train --lopo`
// over three patients writes a loadable model per fold (checked in OpenCV against PyTorch) and a Table 1 whose
// figures `register learned` reproduces on the held-out patient's frames; Ctrl+C stops the trainer. The training
// tests skip when /usr/bin/python3 lacks torch.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/app/cli_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using testing::RunTwinlabel;
using testing::TestDir;

// A small synthetic patient (every frame a ground-truth keyframe) at `dir`; returns its project file.
std::string Patient(const TestDir& dir, const std::string& name, int seed) {
  const std::string scene = dir.File(name);
  auto r = RunTwinlabel("synth --out '" + scene + "' --preset fast --frames 30 --size 96x80 --keyframe-every 1 "
                        "--threads 1 --seed " + std::to_string(seed),
                        dir.path());
  EXPECT_EQ(r.code, 0) << r.err;
  return scene + "/project.twinlabel";
}

bool HaveTrainerDeps() {
  return std::system("/usr/bin/python3 -c 'import torch, onnx, PIL, numpy' >/dev/null 2>&1") == 0;
}

TEST(TrainCli, RefusesATwinWithoutPrototypeRegistrationNamingRegisterCanonical) {
  TestDir dir("train_refuse");
  const std::string registered = Patient(dir, "a", 1);
  const std::string scene = dir.File("a");
  // The same video and labels, but the twin given as its parenchyma mesh alone: no prototype_from_twin.
  const std::string bare = dir.File("bare.twinlabel");
  auto n = RunTwinlabel("new '" + bare + "' --video '" + scene + "/video.mp4' --calib '" + scene + "/calib.yaml' " +
                        "--twin '" + scene + "/twin/parenchyma.ply' --patient p-bare --allow-outside-paths",
                        dir.path());
  ASSERT_EQ(n.code, 0) << n.err;
  auto k = RunTwinlabel("keyframes import '" + bare + "' --poses '" + scene + "/gt.json'", dir.path());
  ASSERT_EQ(k.code, 0) << k.err;
  auto r = RunTwinlabel("train '" + registered + "' '" + bare + "' --out '" + dir.File("m") + "' --lopo", dir.path());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no prototype_from_twin"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("twinlabel register canonical '"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--project " + bare), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.File("m") + "/data")) << "nothing is exported before the check";

  auto h = RunTwinlabel("train '" + registered + "' --out '" + dir.File("m") + "' --holdout nobody", dir.path());
  EXPECT_EQ(h.code, 1);
  EXPECT_NE(h.err.find("--holdout nobody: no such patient (the projects hold synthetic-seed-1)"), std::string::npos)
      << h.err;
  auto u = RunTwinlabel("train '" + registered + "' --out '" + dir.File("m") + "' --holdout x --lopo", dir.path());
  EXPECT_EQ(u.code, 2) << u.err;
}

TEST(TrainCli, MissingTrainerPackagesAreNamedWithTheInstallCommandBeforeAnyExport) {
  TestDir dir("train_deps");
  const std::string a = Patient(dir, "a", 1), b = Patient(dir, "b", 2);
  // A torch that cannot be imported, first on the trainer's path, as on a machine without python3-torch.
  fs::create_directories(dir.File("shadow"));
  std::ofstream(dir.File("shadow/torch.py")) << "raise ImportError('no torch here')\n";
  ASSERT_EQ(::setenv("PYTHONPATH", dir.File("shadow").c_str(), 1), 0);
  auto r = RunTwinlabel("train '" + a + "' '" + b + "' --out '" + dir.File("m") + "' --lopo", dir.path());
  ::unsetenv("PYTHONPATH");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the trainer needs torch"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("make train-deps"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("apt-get install python3-torch"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.File("m") + "/data")) << "nothing is exported before the check";
}

TEST(TrainCli, LopoOverThreePatientsWritesModelsAndATable1ThatRegisterLearnedReproduces) {
  if (!HaveTrainerDeps())
    GTEST_SKIP() << "/usr/bin/python3 lacks torch, onnx, PIL or numpy: run `make train-deps` "
                    "(python3-torch python3-onnx python3-pil python3-numpy)";
  TestDir dir("train_lopo");
  const std::string projects[3] = {Patient(dir, "a", 1), Patient(dir, "b", 2), Patient(dir, "c", 3)};
  const std::string out = dir.File("m");
  const auto t0 = std::chrono::steady_clock::now();
  auto r = RunTwinlabel("train '" + projects[0] + "' '" + projects[1] + "' '" + projects[2] + "' --out '" + out +
                        "' --lopo --epochs 3 --size 32 --width 8 --json",
                        dir.path());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.code, 0) << r.err;
  std::printf("train --lopo over 3 patients: %.1f s\n", s);
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  ASSERT_EQ(doc.at("folds").size(), 3u);
  const std::string table = testing::SlurpFile(out + "/table1.md");
  EXPECT_NE(table.find("| **mean** |"), std::string::npos) << table;
  EXPECT_NE(table.find("| **std** |"), std::string::npos) << table;
  for (size_t k = 0; k < 3; ++k) {
    const nlohmann::json& fold = doc["folds"][k];
    const std::string patient = fold.at("patient").get<std::string>();
    SCOPED_TRACE(patient);
    EXPECT_EQ(patient, "synthetic-seed-" + std::to_string(k + 1));
    EXPECT_NE(table.find("| " + patient + " | 30 |"), std::string::npos) << table;
    EXPECT_EQ(fold.at("frames").get<int>(), 30);
    EXPECT_LE(fold.at("opencv_pytorch_max_diff").get<double>(), 1e-4);
    EXPECT_GT(fold.at("mean_pose_vertex_mm").at("mean").get<double>(), 1.0);
    // The trainer's own figure (PyTorch on the exported images) is the same measurement.
    EXPECT_NEAR(fold.at("pytorch_vertex_mm").get<double>(), fold.at("vertex_mm").at("mean").get<double>(), 0.01);

    // `register learned` with the fold's model on the held-out patient's exported frames gives the same figures.
    const nlohmann::json manifest =
        nlohmann::json::parse(testing::SlurpFile(fold.at("exports")[0].get<std::string>() + "/manifest.json"));
    std::string frames;
    for (const auto& f : manifest.at("frames")) frames += (frames.empty() ? "" : ",") + f.at("frame").dump();
    auto learned = RunTwinlabel("register learned '" + projects[k] + "' --model '" +
                                fold.at("model").get<std::string>() + "' --frames " + frames + " --json",
                                dir.path());
    ASSERT_EQ(learned.code, 0) << learned.err;
    const nlohmann::json l = nlohmann::json::parse(learned.out);
    EXPECT_EQ(l.at("labelled").get<int>(), 30);
    EXPECT_NEAR(l.at("mean_vertex_error_mm").get<double>(), fold.at("vertex_mm").at("mean").get<double>(), 1e-9);
    EXPECT_NEAR(l.at("mean_translation_error_mm").get<double>(), fold.at("translation_mm").at("mean").get<double>(),
                1e-9);
    EXPECT_NEAR(l.at("mean_rotation_error_deg").get<double>(), fold.at("rotation_deg").at("mean").get<double>(), 1e-9);
    EXPECT_TRUE(l.at("training_range_known").get<bool>());
  }
}

TEST(TrainCli, CtrlCStopsTheTrainerAndWritesNoModel) {
  if (!HaveTrainerDeps()) GTEST_SKIP() << "/usr/bin/python3 lacks torch, onnx, PIL or numpy: run `make train-deps`";
  TestDir dir("train_cancel");
  const std::string a = Patient(dir, "a", 1), b = Patient(dir, "b", 2);
  const std::string out = dir.File("m"), err = dir.File("err.txt");
  const std::string log = out + "/folds/synthetic-seed-2/train.log";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (std::freopen(err.c_str(), "w", stderr) == nullptr) ::_exit(99);
    ::execl(TWINLABEL_EXE, TWINLABEL_EXE, "train", a.c_str(), b.c_str(), "--out", out.c_str(), "--holdout",
            "synthetic-seed-2", "--epochs", "1000", "--size", "32", "--width", "8", static_cast<char*>(nullptr));
    ::_exit(98);
  }
  // Wait until the trainer is in its epochs, then press Ctrl+C.
  bool training = false;
  for (int i = 0; i < 600 && !training; ++i) {
    training = testing::SlurpFile(log).find("epoch 2/1000") != std::string::npos;
    if (!training) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(training) << testing::SlurpFile(err);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(20)) {
      ::kill(pid, SIGKILL);
      FAIL() << "train did not stop within 20 s of Ctrl+C";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(testing::SlurpFile(err).find("training cancelled (Ctrl+C); the trainer was stopped"), std::string::npos)
      << testing::SlurpFile(err);
  // The trainer is gone: its log stops growing, and no model was written.
  const std::string before = testing::SlurpFile(log);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(testing::SlurpFile(log), before);
  EXPECT_FALSE(fs::exists(out + "/folds/synthetic-seed-2/pose_net.onnx"));
  EXPECT_FALSE(fs::exists(out + "/table1.md"));
}

}  // namespace
}  // namespace twinlabel
