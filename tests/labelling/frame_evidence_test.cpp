// Frame evidence (issue 19): a training set holds only frames whose labels the image supports. A synthetic scene
// with black, smoky, blurred and repeated frames made here (its video re-encoded with those frames degraded):
// `check` flags every such frame, and no export format takes them by default; the manifests count them by reason.
#include "labelling/frame_evidence.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "assets/video_writer.h"
#include "labelling/anomaly_check.h"
#include "labelling/dataset_export.h"
#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

// Re-encodes the video at `path` with each frame passed through `edit(index, previous_original, frame)`.
void EditVideo(const std::string& path, double fps,
               const std::function<void(int64_t, const cv::Mat&, cv::Mat&)>& edit) {
  auto source = VideoSource::Open(path);
  ASSERT_TRUE(source.ok()) << source.status().message();
  const VideoInfo info = (*source)->info();
  std::vector<cv::Mat> frames;
  for (int64_t i = 0; i < info.frame_count; ++i) {
    auto f = (*source)->Frame(i);
    ASSERT_TRUE(f.ok()) << f.status().message();
    frames.push_back(f->clone());
  }
  source->reset();
  VideoWriterOptions wo;
  wo.fps = fps;
  const std::string tmp = path + ".edited.mp4";
  auto writer = VideoWriter::Open(tmp, info.width, info.height, wo);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  for (size_t i = 0; i < frames.size(); ++i) {
    cv::Mat out = frames[i].clone();
    edit(static_cast<int64_t>(i), i > 0 ? frames[i - 1] : cv::Mat(), out);
    ASSERT_TRUE((*writer)->Write(out).ok());
  }
  ASSERT_TRUE((*writer)->Close().ok());
  fs::rename(tmp, path);
}

struct Span {
  const char* type;
  int64_t first, last;
};

// Black 20-31 (the 12-frame scope-out, whose poses tracking interpolated), smoke 44-51, blur 64-71, and
// frame 84 a repeat of 83.
constexpr Span kSpans[] = {{"black_frames", 20, 31}, {"smoke", 44, 51}, {"blurred", 64, 71},
                           {"duplicated_frames", 84, 84}};

void Degrade(int64_t i, const cv::Mat& previous, cv::Mat& frame) {
  if (i >= 20 && i <= 31) {
    cv::randu(frame, cv::Scalar::all(0), cv::Scalar::all(6));  // a black frame with sensor noise
  } else if (i >= 44 && i <= 51) {
    frame.convertTo(frame, -1, 0.25, 0.75 * 190);  // dense white haze
  } else if (i >= 64 && i <= 71) {
    cv::GaussianBlur(frame, frame, cv::Size(0, 0), 4.0);
  } else if (i == 84) {
    previous.copyTo(frame);
  }
}

class FrameEvidenceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cv::setRNGSeed(7);
    project_ = new testing::SynthProject(testing::MakeSynthProject("evidence", 96, 160, 128, 12));
    EditVideo(project_->store->ResolvePath(project_->sequence.video_path), project_->sequence.fps, Degrade);
    // As the issue found: tracking bridged the black gap with interpolated poses of confidence 0.1.
    std::vector<FramePose> bridged;
    for (int64_t f = 20; f <= 31; ++f) {
      FramePose p{f, project_->gt.frames[static_cast<size_t>(f)].cam_from_twin, PoseSource::kInterpolated, {}};
      p.quality.confidence = 0.1;
      bridged.push_back(p);
    }
    ASSERT_TRUE(project_->store->WriteFramePoses(project_->sequence.id, bridged).ok());
  }
  static void TearDownTestSuite() {
    fs::remove_all(project_->dir);
    delete project_;
  }
  static testing::SynthProject* project_;
};
testing::SynthProject* FrameEvidenceTest::project_ = nullptr;

TEST_F(FrameEvidenceTest, CheckFlagsEveryDegradedFrameAndNothingElseFromTheImage) {
  FrameEvidenceOptions evidence;
  evidence.measure_content = true;
  Job job;
  evidence.job = &job;
  auto result = RunAnomalyCheck(*project_->store, project_->sequence, evidence);
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_TRUE(result->evidence.content_measured);
  EXPECT_EQ(result->evidence.content_frames, 96);
  EXPECT_GT(result->evidence.content_frames_per_second, 0);
  EXPECT_DOUBLE_EQ(job.progress(), 1.0);
  std::map<int64_t, std::set<std::string>> content_at;
  for (const AnomalyRecord& a : result->open) {
    const auto type = AnomalyTypeFromName(a.type);
    ASSERT_TRUE(type) << a.type;
    if (!IsFrameContentAnomaly(*type)) continue;
    for (int64_t f = a.first; f <= a.last; ++f) content_at[f].insert(a.type);
  }
  for (const Span& s : kSpans)
    for (int64_t f = s.first; f <= s.last; ++f) EXPECT_TRUE(content_at[f].count(s.type)) << s.type << " at " << f;
  for (const auto& [flagged_frame, types] : content_at) {
    const int64_t frame = flagged_frame;  // clang 14 (the sanitizer build) cannot capture a structured binding
    const bool degraded = std::any_of(std::begin(kSpans), std::end(kSpans),
                                      [&](const Span& s) { return frame >= s.first && frame <= s.last; });
    EXPECT_TRUE(degraded) << *types.begin() << " at clean frame " << frame;
  }
  // One flag per span, and the interpolated bridge (12 frames > 0.25 s at the scene's fps) is flagged too.
  auto count = [&](const std::string& type) {
    return std::count_if(result->open.begin(), result->open.end(), [&](const AnomalyRecord& a) { return a.type == type; });
  };
  EXPECT_EQ(count("black_frames"), 1);
  EXPECT_EQ(count("smoke"), 1);
  EXPECT_EQ(count("blurred"), 1);
  const bool long_bridge = 12 > std::llround(0.25 * project_->sequence.fps);
  EXPECT_EQ(count("interpolated_span"), long_bridge ? 1 : 0);

  // A check without the video keeps the content flags it cannot measure.
  auto again = RunAnomalyCheck(*project_->store, project_->sequence);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_FALSE(again->evidence.content_measured);
  EXPECT_EQ(again->evidence.content_flags_kept, count("black_frames") + count("smoke") + count("blurred") +
                                                    count("duplicated_frames") + count("scene_cut") +
                                                    count("blank_frames") + count("overexposed") +
                                                    count("underexposed"));
  auto stored = project_->store->ListAnomalies(project_->sequence.id);
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->size(), result->open.size());

  // Export, every format: no degraded frame goes out; the manifests count them by reason.
  for (const ExportFormat format : {ExportFormat::kCsv, ExportFormat::kRegression, ExportFormat::kBop}) {
    DatasetExportOptions o;
    o.format = format;
    o.size = 32;
    o.out_dir = (project_->dir / ("out" + std::to_string(static_cast<int>(format)))).string();
    Job export_job;
    auto r = ExportDataset(*project_->store, o, export_job);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->frames_written, 96 - 12 - 8 - 8 - 1);
    ASSERT_EQ(r->exclusions.size(), 1u);
    const ExportExclusions& ex = r->exclusions.front();
    EXPECT_TRUE(ex.content_checked);
    EXPECT_EQ(ex.counts.at("flag:black_frames"), 12);
    EXPECT_EQ(ex.counts.at("flag:smoke"), 8);
    EXPECT_EQ(ex.counts.at("flag:blurred"), 8);
    EXPECT_EQ(ex.counts.at("flag:duplicated_frames"), 1);
    EXPECT_EQ(ex.counts.size(), 4u);
    const nlohmann::json doc = ReadJson(r->exclusions_path);
    EXPECT_EQ(doc["counts"]["flag:black_frames"], 12);
    EXPECT_EQ(doc["frames_excluded"], 29);
    const nlohmann::json& ranges = doc["sequences"][0]["ranges"];
    ASSERT_EQ(ranges.size(), 4u);
    EXPECT_EQ(ranges[0]["first"], 20);
    EXPECT_EQ(ranges[0]["last"], 31);
    EXPECT_EQ(ranges[0]["reason"], "flag:black_frames");
    if (format == ExportFormat::kRegression) {
      const nlohmann::json manifest = ReadJson(fs::path(o.out_dir) / "manifest.json");
      EXPECT_EQ(manifest["excluded"], doc);
      for (const auto& f : manifest["frames"]) {
        const int64_t frame = f["frame"];
        for (const Span& s : kSpans) EXPECT_FALSE(frame >= s.first && frame <= s.last) << frame;
      }
    }
  }
  // Opting back in: the flagged frames return; the black frames' interpolated poses (all but keyframe 24) still
  // need their own opt-in.
  DatasetExportOptions o;
  o.format = ExportFormat::kCsv;
  o.out_dir = (project_->dir / "all").string();
  o.filter.include_flagged = true;
  Job j1;
  auto flagged = ExportDataset(*project_->store, o, j1);
  ASSERT_TRUE(flagged.ok());
  EXPECT_EQ(flagged->frames_written, 96 - 11);
  EXPECT_EQ(flagged->exclusions.front().counts.at("interpolated"), 11);
  o.filter.include_interpolated = true;
  Job j2;
  EXPECT_EQ(ExportDataset(*project_->store, o, j2)->frames_written, 96);
}

TEST(FrameContentAnomalies, ExposureCutsAndRepeatsAgainstTheSequencesOwnFigures) {
  VideoContentScan scan;
  for (int i = 0; i < 60; ++i) {
    FrameContent c;
    c.mean = 90 + (i % 5);
    c.stddev = 30;
    c.dark_fraction = 0.2;  // a scope's dark corners
    c.bright_fraction = 0.02;
    c.contrast = 100 + (i % 3);
    c.spread = 70 + (i % 3);
    c.sharpness = 8 + 0.1 * (i % 4);
    scan.frames.push_back(c);
    scan.difference.push_back(i == 0 ? 0.0 : 4.0 + 0.2 * (i % 3));
  }
  for (int i = 10; i <= 12; ++i) scan.frames[i].bright_fraction = 0.45;  // overexposed
  for (int i = 20; i <= 21; ++i) scan.frames[i].mean = 25;               // underexposed, not black
  scan.difference[30] = 60;                                              // a cut into a new scene
  scan.difference[40] = 0.02;                                            // a repeated frame
  scan.frames[50].dark_fraction = 0.99;                                  // one black frame
  scan.difference[50] = scan.difference[51] = 80;                        // (its steps are not cuts)
  const std::vector<AnomalyFlag> flags = DetectFrameContentAnomalies(scan, AnomalyOptions());
  std::vector<std::tuple<std::string, int64_t, int64_t>> got;
  for (const AnomalyFlag& f : flags) got.emplace_back(AnomalyTypeName(f.type), f.first, f.last);
  const std::vector<std::tuple<std::string, int64_t, int64_t>> want = {
      {"overexposed", 10, 12}, {"underexposed", 20, 21}, {"scene_cut", 30, 30},
      {"duplicated_frames", 40, 40}, {"black_frames", 50, 50}};
  EXPECT_EQ(got, want);
  for (const AnomalyFlag& f : flags) EXPECT_GE(f.severity, 1.0) << AnomalyTypeName(f.type);
}

TEST(PoseEvidenceAnomalies, LongInterpolatedRunsGapsAndLowConfidenceRuns) {
  std::vector<PoseSample> samples;
  for (int64_t f = 0; f < 100; ++f) {
    PoseSample s;
    s.frame = f;
    s.is_tracked = true;
    s.confidence = 0.8;
    s.is_keyframe = f % 50 == 0;
    s.is_interpolated = (f >= 10 && f <= 19) || (f >= 30 && f <= 34);  // 10 frames (> 8 at 30 fps) and 5
    if (f >= 60 && f <= 62) s.confidence = 0.1;                        // a run of 3: flagged
    if (f >= 70 && f <= 71) s.confidence = 0.1;                        // a run of 2: not
    samples.push_back(s);
  }
  const std::vector<TrackGap> gaps = {{80, 89, "no_content"}};
  const std::vector<AnomalyFlag> flags = DetectPoseEvidenceAnomalies(samples, gaps, 30.0, AnomalyOptions());
  std::vector<std::tuple<std::string, int64_t, int64_t, double>> got;
  for (const AnomalyFlag& f : flags) got.emplace_back(AnomalyTypeName(f.type), f.first, f.last, f.value);
  const std::vector<std::tuple<std::string, int64_t, int64_t, double>> want = {
      {"interpolated_span", 10, 19, 10.0}, {"low_confidence", 60, 62, 0.1}, {"tracking_gap", 80, 89, 10.0}};
  EXPECT_EQ(got, want);
}

// The real laparoscopic clip (circular scope view with black corners, specular highlights, camera motion) is not
// flagged all over: the relative rules adapt to its own levels.
TEST(FrameContentAnomalies, TheRealClipIsNotFlaggedAllOver) {
  const fs::path path = fs::path(TWINLABEL_SHARED_DATA_DIR) / "lap-video-rvim" / "endo.mp4";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data not found: " << path;
  VideoOpenOptions vo;
  vo.grey = true;
  vo.index_cache_path = (fs::temp_directory_path() / ("twinlabel_evidence_index_" + std::to_string(::getpid()))).string();
  auto video = VideoSource::Open(path.string(), vo);
  ASSERT_TRUE(video.ok()) << video.status().message();
  auto scan = ScanVideoContent(**video, FrameContentOptions());
  ASSERT_TRUE(scan.ok()) << scan.status().message();
  ASSERT_EQ(scan->frames.size(), 250u);
  int64_t flagged = 0;
  std::string listed;
  for (const AnomalyFlag& f : DetectFrameContentAnomalies(*scan, AnomalyOptions())) {
    flagged += f.last - f.first + 1;
    listed += std::string(" ") + AnomalyTypeName(f.type) + " " + std::to_string(f.first) + "-" + std::to_string(f.last);
  }
  std::printf("[ figures  ] endo.mp4: %lld of 250 frames under frame-content flags (%s ), scan %.0f frames/s\n",
              static_cast<long long>(flagged), listed.c_str(), scan->frames_per_second);
  EXPECT_LE(flagged, 12) << listed;  // under 5 %
  fs::remove(vo.index_cache_path);
}

TEST(AnomalyTypes, EveryTypeHasAReadableLabelAndDescription) {
  for (const AnomalyType t : AllAnomalyTypes()) {
    const std::string name = AnomalyTypeName(t);
    EXPECT_EQ(AnomalyTypeFromName(name), t);
    const std::string label = AnomalyTypeLabel(name);
    EXPECT_FALSE(label.empty()) << name;
    EXPECT_EQ(label.find('_'), std::string::npos) << name;
    EXPECT_STRNE(AnomalyTypeDescription(name), "") << name;
  }
  EXPECT_EQ(AnomalyTypeLabel("black_frames"), "black frames");
  EXPECT_TRUE(IsFrameContentAnomaly(AnomalyType::kSmoke));
  EXPECT_FALSE(IsFrameContentAnomaly(AnomalyType::kInterpolatedSpan));
}

}  // namespace
}  // namespace twinlabel
