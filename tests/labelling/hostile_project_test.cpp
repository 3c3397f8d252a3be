// Odd situations around a project (issue 12): a calibration for another resolution, a video replaced by one of
// another size, a full disk during export (RLIMIT_FSIZE in a child process, and a real full tmpfs when this
// process may mount one), and a read-only project file. Each must fail clearly and leave the project intact.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "assets/calibration_io.h"
#include "assets/synth_writer.h"
#include "labelling/dataset_export.h"
#include "labelling/edit_commands.h"
#include "labelling/project_setup.h"
#include "labelling/sequence_context.h"
#include "labelling/undo_stack.h"
#include "tests/labelling/export_fixture.h"
#include "tests/labelling/store_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;
using testing_util::IntegrityCheck;
using testing_util::ReadBytes;
using testing_util::TempDir;

std::string TestName() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "_" + info->name();
}

// What a project holds, to compare before and after.
struct Contents {
  size_t sequences = 0, keyframes = 0, poses = 0, audit = 0;
  bool operator==(const Contents&) const = default;
};

Contents Read(const std::string& path) {
  Contents c;
  auto store = ProjectStore::Open(path, OpenMode::kReadOnly);
  EXPECT_TRUE(store.ok()) << store.status().message();
  if (!store.ok()) return c;
  auto seqs = (*store)->ListSequences();
  c.sequences = seqs->size();
  for (const SequenceRecord& s : *seqs) {
    c.keyframes += (*store)->ListKeyframes(s.id)->size();
    c.poses += (*store)->ReadFramePoses(s.id)->size();
  }
  c.audit = (*store)->ReadAudit()->size();
  return c;
}

// Files an interrupted export left under their final names must be whole: images decode, JSON parses, and no
// temporary file is left. Returns the number of files checked.
int ExpectOnlyWholeFiles(const fs::path& dir) {
  int checked = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    const std::string name = e.path().string();
    EXPECT_NE(ext, ".part") << name;
    EXPECT_NE(ext, ".tmp") << name;
    if (ext == ".jpg" || ext == ".png") {
      EXPECT_FALSE(cv::imread(name, cv::IMREAD_UNCHANGED).empty()) << "truncated image " << name;
      ++checked;
    } else if (ext == ".json") {
      std::ifstream in(name);
      EXPECT_FALSE(nlohmann::json::parse(in, nullptr, false).is_discarded()) << "truncated JSON " << name;
      ++checked;
    }
  }
  return checked;
}

// A small scene written to disk (video, calibration, twin) without a project.
SynthWriteResult WriteScene(const fs::path& dir, int width, int height, int frames = 6) {
  SynthSceneOptions so;
  so.num_frames = frames;
  so.width = width;
  so.height = height;
  so.seed = 5;
  auto written = WriteSynthScene(dir.string(), MakeSynthScene(so));
  EXPECT_TRUE(written.ok()) << written.status().message();
  return written.ok() ? *written : SynthWriteResult{};
}

TEST(HostileProject, CalibrationForAnotherResolutionIsScaledOrRefused) {
  TempDir dir;
  const SynthWriteResult scene = WriteScene(dir.path() / "scene", 160, 128);
  auto calibration = LoadCalibration(scene.calibration_path);
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  // The same lens calibrated at twice the size (a pure resize) and at an unrelated size.
  Calibration doubled = *calibration;
  doubled.left = calibration->left.Scaled(2.0, 2.0);
  doubled.left.width = 320;
  doubled.left.height = 256;
  ASSERT_TRUE(SaveCalibration(dir.File("doubled.yaml"), doubled).ok());
  Calibration other = *calibration;
  other.left.width = 200;
  other.left.height = 100;
  ASSERT_TRUE(SaveCalibration(dir.File("other.yaml"), other).ok());

  auto store = ProjectStore::Create(dir.File("p.twinlabel"));
  ASSERT_TRUE(store.ok());
  AddSequenceOptions add;
  add.video_path = scene.video_path;
  add.twin_path = scene.twin_path;
  add.calibration_path = dir.File("other.yaml");
  auto refused = AddSequenceFromFiles(**store, add);
  ASSERT_FALSE(refused.ok());
  const std::string& why = refused.status().message();
  EXPECT_NE(why.find("200x100"), std::string::npos) << why;
  EXPECT_NE(why.find("160x128"), std::string::npos) << why;
  EXPECT_NE(why.find("other.yaml"), std::string::npos) << why;
  EXPECT_TRUE((*store)->ListSequences()->empty());
  EXPECT_TRUE((*store)->ListTwins()->empty());

  add.calibration_path = dir.File("doubled.yaml");
  auto scaled = AddSequenceFromFiles(**store, add);
  ASSERT_TRUE(scaled.ok()) << scaled.status().message();
  ASSERT_EQ(scaled->warnings.size(), 1u);
  EXPECT_NE(scaled->warnings[0].find("scaled"), std::string::npos) << scaled->warnings[0];
  EXPECT_NEAR(scaled->sequence.fx, calibration->left.fx, 1e-9);
  EXPECT_NEAR(scaled->sequence.cx, calibration->left.cx, 1e-9);
  EXPECT_EQ(scaled->sequence.width, 160);

  // The sequence's video replaced by one of another size: refused where the sequence is used.
  auto ctx = LoadSequenceContext(**store, scaled->sequence);
  ASSERT_TRUE(ctx.ok()) << ctx.status().message();
  ctx->video.reset();
  const SynthWriteResult small = WriteScene(dir.path() / "small", 96, 64);
  fs::copy_file(small.video_path, scene.video_path, fs::copy_options::overwrite_existing);
  fs::remove(scene.video_path + ".twinlabel-index");
  auto replaced = LoadSequenceContext(**store, scaled->sequence);
  ASSERT_FALSE(replaced.ok());
  EXPECT_NE(replaced.status().message().find("96x64"), std::string::npos) << replaced.status().message();
  EXPECT_NE(replaced.status().message().find("160x128"), std::string::npos) << replaced.status().message();
}

// Runs an export in a child process whose files may not grow past `limit_bytes` (writes then fail with EFBIG,
// as on a full disk); returns the child's export message ("ok" when it succeeded).
std::string ExportUnderFileSizeLimit(const std::string& project, const DatasetExportOptions& options,
                                     rlim_t limit_bytes) {
  int fds[2];
  if (::pipe(fds) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    std::string message;
    {
      auto store = ProjectStore::Open(project);  // before the limit: SQLite sizes its -shm file here
      if (!store.ok()) {
        message = "open: " + store.status().message();
      } else {
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{limit_bytes, limit_bytes};
        ::setrlimit(RLIMIT_FSIZE, &limit);
        Job job;
        auto result = ExportDataset(**store, options, job);
        message = result.ok() ? "ok" : result.status().message();
      }
    }
    const ssize_t n = ::write(fds[1], message.data(), message.size());
    _exit(n == static_cast<ssize_t>(message.size()) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string message;
  char buf[512];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof(buf))) > 0;) message.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return "child died (status " + std::to_string(status) + ")";
  return message;
}

TEST(HostileProject, FullDiskDuringExportFailsClearlyAndKeepsTheProject) {
  testing::SynthProject p = testing::MakeSynthProject(TestName());
  const std::string project = p.store->path();
  p.store.reset();
  const Contents before = Read(project);
  ASSERT_GT(before.poses, 0u);
  int runs = 0;
  for (ExportFormat format : {ExportFormat::kRegression, ExportFormat::kBop, ExportFormat::kCsv}) {
    for (rlim_t limit : {rlim_t{4096}, rlim_t{6000}}) {
      SCOPED_TRACE("format " + std::to_string(static_cast<int>(format)) + ", limit " + std::to_string(limit));
      DatasetExportOptions options;
      options.format = format;
      options.out_dir = (p.dir / ("out_" + std::to_string(runs))).string();
      options.threads = 2;
      const std::string message = ExportUnderFileSizeLimit(project, options, limit);
      ++runs;
      ASSERT_NE(message, "ok") << "the export fitted under the limit; make the limit smaller";
      EXPECT_NE(message.find("disk full"), std::string::npos) << message;
      EXPECT_NE(message.find(options.out_dir), std::string::npos) << message;
      ExpectOnlyWholeFiles(options.out_dir);
      EXPECT_EQ(IntegrityCheck(project), "ok");
      EXPECT_EQ(Read(project), before);
      // With room again the same export completes (resuming over what was written).
      Job job;
      auto store = ProjectStore::Open(project);
      ASSERT_TRUE(store.ok());
      auto again = ExportDataset(**store, options, job);
      ASSERT_TRUE(again.ok()) << again.status().message();
      EXPECT_GT(ExpectOnlyWholeFiles(options.out_dir), 0);
    }
  }
  EXPECT_EQ(Read(project), before);
  std::printf("[ figures  ] full disk (RLIMIT_FSIZE): %d exports failed with a message, project intact, then "
              "completed\n", runs);
  fs::remove_all(p.dir);
}

TEST(HostileProject, FullDiskDuringAProjectWriteRollsBackAndKeepsEarlierWork) {
  TempDir dir;
  const std::string project = dir.File("p.twinlabel");
  int64_t seq = 0;
  {
    auto store = ProjectStore::Create(project);
    ASSERT_TRUE(store.ok());
    SequenceRecord s;
    s.video_path = "video.mp4";
    s.frame_count = 100000;
    seq = *(*store)->AddSequence(s);
    KeyframeRecord k;
    k.sequence_id = seq;
    k.frame = 5;
    ASSERT_TRUE((*store)->PutKeyframe(k).ok());
  }
  const Contents before = Read(project);
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    std::string message;
    {
      auto store = ProjectStore::Open(project);
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit limit{64 * 1024, 64 * 1024};  // the WAL cannot grow past 64 KiB: the batch needs ~1.5 MB
      ::setrlimit(RLIMIT_FSIZE, &limit);
      std::vector<FramePose> poses(20000);
      for (size_t i = 0; i < poses.size(); ++i) poses[i].frame = static_cast<int64_t>(i);
      const Status s = store.ok() ? (*store)->WriteFramePoses(seq, poses) : store.status();
      message = s.ok() ? "ok" : s.message();
    }
    const ssize_t n = ::write(fds[1], message.data(), message.size());
    _exit(n == static_cast<ssize_t>(message.size()) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string message;
  char buf[512];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof(buf))) > 0;) message.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  ASSERT_NE(message, "ok");
  EXPECT_NE(message.find("full"), std::string::npos) << message;
  EXPECT_EQ(IntegrityCheck(project), "ok");
  EXPECT_EQ(Read(project), before);
  std::printf("[ figures  ] full disk during a 20000-pose write: \"%s\"; rolled back, earlier work intact\n",
              message.c_str());
}

// A tmpfs of `kib` KiB mounted at `dir` for the fixture's lifetime (needs root in a namespace that allows it).
class TinyTmpfs {
 public:
  TinyTmpfs(const fs::path& dir, int kib) : dir_(dir) {
    fs::create_directories(dir);
    const std::string size = "size=" + std::to_string(kib) + "k";
    mounted_ = ::mount("tmpfs", dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, size.c_str()) == 0;
  }
  ~TinyTmpfs() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }

 private:
  fs::path dir_;
  bool mounted_ = false;
};

TEST(HostileProject, RealFullTmpfsDuringExport) {
  testing::SynthProject p = testing::MakeSynthProject(TestName());
  const std::string project = p.store->path();
  const Contents before = Read(project);
  int runs = 0;
  for (ExportFormat format : {ExportFormat::kRegression, ExportFormat::kBop}) {
    TinyTmpfs full(p.dir / ("full_" + std::to_string(runs)), 96);
    if (!full.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (not root?); the RLIMIT_FSIZE test covers this";
    DatasetExportOptions options;
    options.format = format;
    options.out_dir = (p.dir / ("full_" + std::to_string(runs)) / "out").string();
    options.size = 448;  // large JPEGs: the 96 KiB fill up part way through the frames
    Job job;
    auto result = ExportDataset(*p.store, options, job);
    ++runs;
    ASSERT_FALSE(result.ok()) << "the export fitted in the tmpfs";
    EXPECT_NE(result.status().message().find("disk full"), std::string::npos) << result.status().message();
    ExpectOnlyWholeFiles(options.out_dir);
  }
  p.store.reset();
  EXPECT_EQ(IntegrityCheck(project), "ok");
  EXPECT_EQ(Read(project), before);
  std::printf("[ figures  ] full disk (96 KiB tmpfs, ENOSPC): %d exports failed with a message, project intact\n",
              runs);
  fs::remove_all(p.dir);
}

TEST(HostileProject, VideoPathToADeviceOrFifoIsRefusedWithoutReadingIt) {
  testing::SynthProject p = testing::MakeSynthProject(TestName());
  const std::string fifo = (p.dir / "video.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  int refused = 0;
  for (const std::string& target : {fifo, std::string("/dev/zero")}) {
    SCOPED_TRACE(target);
    SequenceRecord odd = p.sequence;
    odd.id = 0;
    odd.name = "odd_" + std::to_string(refused);
    odd.video_path = target;
    auto id = p.store->AddSequence(odd);
    ASSERT_TRUE(id.ok()) << id.status().message();
    auto stored = p.store->GetSequence(*id);
    ASSERT_TRUE(stored.ok());
    // Opening a FIFO without a writer would block here for ever.
    auto ctx = LoadSequenceContext(*p.store, *stored);
    ASSERT_FALSE(ctx.ok());
    EXPECT_NE(ctx.status().message().find("neither a file nor an image folder"), std::string::npos)
        << ctx.status().message();
    ++refused;
  }
  EXPECT_TRUE(LoadSequenceContext(*p.store, p.sequence).ok());
  p.store.reset();
  fs::remove_all(p.dir);
}

TEST(HostileProject, ReadOnlyProjectFileExportsButRefusesEdits) {
  testing::SynthProject p = testing::MakeSynthProject(TestName());
  const std::string project = p.store->path();
  const int64_t seq = p.sequence.id;
  p.store.reset();
  const Contents before = Read(project);
  const std::string bytes = ReadBytes(project);
  fs::permissions(project, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  {
    auto store = ProjectStore::Open(project);
    ASSERT_TRUE(store.ok()) << store.status().message();
    ASSERT_TRUE((*store)->read_only());
    UndoStack undo(**store);
    const Status edit = undo.Apply(MakeSetKeyframe(seq, 3, Rigid3::Identity()));
    ASSERT_FALSE(edit.ok());
    EXPECT_NE(edit.message().find("read-only"), std::string::npos) << edit.message();
    EXPECT_NE(edit.message().find("permissions"), std::string::npos) << edit.message();
    EXPECT_FALSE(undo.CanUndo());
    AddSequenceOptions add;
    add.video_path = "other.mp4";
    add.calibration_path = "c.yaml";
    add.twin_path = "t";
    auto added = AddSequenceFromFiles(**store, add);
    ASSERT_FALSE(added.ok());
    EXPECT_NE(added.status().message().find("read-only"), std::string::npos) << added.status().message();
    DatasetExportOptions options;
    options.format = ExportFormat::kCsv;
    options.out_dir = (p.dir / "csv").string();
    Job job;
    auto exported = ExportDataset(**store, options, job);
    ASSERT_TRUE(exported.ok()) << exported.status().message();
    EXPECT_GT(exported->frames_written, 0);
  }
  EXPECT_EQ(ReadBytes(project), bytes);
  fs::permissions(project, fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(Read(project), before);
  fs::remove_all(p.dir);
}

}  // namespace
}  // namespace twinlabel
