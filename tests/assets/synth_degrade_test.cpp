#include "assets/synth_degrade.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "assets/synth_effects.h"
#include "assets/synth_overlay.h"
#include "assets/synth_render.h"
#include "assets/synth_scene.h"

namespace twinlabel {
namespace {

uint32_t Bit(SynthDegradation kind) { return static_cast<uint32_t>(kind); }

bool SameFrame(const SynthFrameDegrade& a, const SynthFrameDegrade& b) {
  return a.black == b.black && a.blank == b.blank && a.smoke_density == b.smoke_density && a.blur_px == b.blur_px &&
         a.blur_angle_rad == b.blur_angle_rad && a.gain == b.gain && a.duplicate == b.duplicate &&
         a.shown_frame == b.shown_frame && a.pan_rad == b.pan_rad;
}

int CountSpans(const SynthConditionSchedule& s, SynthDegradation kind) {
  int n = 0;
  for (const auto& span : s.spans) n += span.kind == kind;
  return n;
}

TEST(SynthDegrade, NamesParseAndBadNamesAreRefused) {
  StatusOr<uint32_t> bits = DegradationsFromNames("black, smoke,leave-view");
  ASSERT_TRUE(bits.ok()) << bits.status().message();
  EXPECT_EQ(*bits, Bit(SynthDegradation::kBlack) | Bit(SynthDegradation::kSmoke) | Bit(SynthDegradation::kLeaveView));
  EXPECT_EQ(DegradationNames(*bits), (std::vector<std::string>{"black", "smoke", "leave-view"}));
  EXPECT_EQ(*DegradationsFromNames("all"), kAllSynthDegradations);
  EXPECT_EQ(*DegradationsFromNames("none"), 0u);
  const StatusOr<uint32_t> bad = DegradationsFromNames("black,bogus");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bogus"), std::string::npos);
  SynthDegradeOptions o;
  EXPECT_TRUE(o.Check());
  o.black_s = 4.5;  // longer than 80 % of its 5 s period
  EXPECT_FALSE(o.Check());
}

TEST(SynthDegrade, ScheduleIsDeterministicFromTheSeed) {
  SynthDegradeOptions o;
  o.enabled = kAllSynthDegradations;
  const SynthConditionSchedule a = MakeDegradeSchedule(o, 3000, 60.0, 7);
  const SynthConditionSchedule b = MakeDegradeSchedule(o, 3000, 60.0, 7);
  const SynthConditionSchedule c = MakeDegradeSchedule(o, 3000, 60.0, 8);
  ASSERT_EQ(a.frames.size(), 3000u);
  int different = 0;
  for (size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_TRUE(SameFrame(a.frames[i], b.frames[i])) << i;
    different += !SameFrame(a.frames[i], c.frames[i]);
  }
  EXPECT_GT(different, 100);
  // Enabling another kind does not move the black gaps.
  SynthDegradeOptions only_black;
  only_black.enabled = Bit(SynthDegradation::kBlack);
  const SynthConditionSchedule d = MakeDegradeSchedule(only_black, 3000, 60.0, 7);
  for (size_t i = 0; i < a.frames.size(); ++i) { EXPECT_EQ(a.frames[i].black, d.frames[i].black) << i; }
}

TEST(SynthDegrade, PeriodsAndDurationsAreRespected) {
  SynthDegradeOptions o;
  o.enabled = kAllSynthDegradations;
  const double fps = 60;
  const int n = 3000;  // 50 s
  const SynthConditionSchedule s = MakeDegradeSchedule(o, n, fps, 3);
  // One event per period window; the last, incomplete window holds one only when its event starts in time.
  EXPECT_EQ(CountSpans(s, SynthDegradation::kBlack), 10);
  EXPECT_EQ(CountSpans(s, SynthDegradation::kBlur), 5);
  EXPECT_GE(CountSpans(s, SynthDegradation::kSmoke), 4);
  EXPECT_LE(CountSpans(s, SynthDegradation::kSmoke), 5);
  EXPECT_GE(CountSpans(s, SynthDegradation::kLeaveView), 2);
  EXPECT_LE(CountSpans(s, SynthDegradation::kLeaveView), 3);
  bool dense = false, partial = false;
  for (const auto& span : s.spans) {
    const double duration = (span.last - span.first + 1) / fps;
    switch (span.kind) {
      case SynthDegradation::kBlack: {
        EXPECT_NEAR(duration, 0.2, 0.5 / fps);
        const int window = static_cast<int>(span.first / (5 * fps));
        EXPECT_EQ(static_cast<int>(span.last / (5 * fps)), window) << "a gap leaves its 5 s window";
        break;
      }
      case SynthDegradation::kBlank:
        for (int i = span.first; i <= span.last; ++i) { EXPECT_FALSE(s.frames[i].black) << i; }
        break;
      case SynthDegradation::kSmoke:
        EXPECT_GE(duration, 2.0 - 1 / fps);
        EXPECT_LE(duration, 5.0 + 1 / fps);
        dense |= span.peak >= 0.9;
        partial |= span.peak <= 0.7;
        break;
      case SynthDegradation::kBlur:
        EXPECT_GE(span.peak, 10.0);
        EXPECT_LE(span.peak, 25.0);
        for (int i = span.first; i <= span.last; ++i) { EXPECT_GT(s.frames[i].blur_px, 0.55 * span.peak); }
        break;
      case SynthDegradation::kExposure:
        EXPECT_TRUE(span.peak == 0.6 || span.peak == 1.5);
        break;
      case SynthDegradation::kLeaveView: {
        // Turns away over 0.35 s, stays at the full angle at least 0.3 s, turns back.
        int full = 0;
        for (int i = span.first; i <= span.last; ++i) full += std::abs(s.frames[i].pan_rad) >= o.leave_angle_rad - 1e-9;
        EXPECT_GE(full, static_cast<int>(0.3 * fps) - 1);
        EXPECT_LT(std::abs(s.frames[span.first].pan_rad), 0.1);
        break;
      }
      default: break;
    }
  }
  EXPECT_TRUE(dense && partial);
  int duplicates = 0;
  for (int i = 0; i < n; ++i) {
    if (!s.frames[i].duplicate) {
      EXPECT_EQ(s.frames[i].shown_frame, i);
      continue;
    }
    ++duplicates;
    EXPECT_GT(i, 0);
    EXPECT_EQ(s.frames[i].shown_frame, i - 1);
    EXPECT_FALSE(s.frames[i - 1].duplicate) << "two duplicates in a row at " << i;
  }
  EXPECT_NEAR(duplicates, 25, 15);  // 0.5 per second over 50 s
  // A clean schedule does nothing.
  const SynthConditionSchedule clean = MakeDegradeSchedule(SynthDegradeOptions(), n, fps, 3);
  EXPECT_TRUE(clean.spans.empty());
}

// One rendered frame of a small scene and its twin mask, to degrade by hand-made schedules.
class SynthEffects : public ::testing::Test {
 protected:
  void SetUp() override {
    SynthSceneOptions o;
    o.num_frames = 60;
    o.width = 160;
    o.height = 128;
    o.fps = 30;
    o.seed = 2;
    scene_ = MakeSynthScene(o);
    SynthRenderer renderer(scene_);
    for (int i : {0, 45}) {
      SynthFrame f = renderer.Render(i);
      frames_.push_back(f.bgr);
      cv::Mat mask(f.labels.size(), CV_8UC1);
      for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x) {
          const int16_t l = f.labels.at<int16_t>(y, x);
          mask.at<uint8_t>(y, x) = l >= 0 && l < static_cast<int>(scene_.kidney.twin.structures.size()) ? 255 : 0;
        }
      masks_.push_back(mask);
    }
    schedule_ = MakeDegradeSchedule(SynthDegradeOptions(), 60, 30.0, 5);
  }
  cv::Mat Degraded(int which, int index) {
    cv::Mat out = frames_[which].clone();
    ApplyDegradations(schedule_, index, masks_[which], out);
    return out;
  }
  // Mean absolute fine detail (image minus its blur) over the organ.
  double Detail(const cv::Mat& bgr) const {
    cv::Mat grey, smooth, diff;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(grey, CV_32F);
    cv::GaussianBlur(grey, smooth, cv::Size(0, 0), 2.0);
    cv::absdiff(grey, smooth, diff);
    return cv::mean(diff, masks_[0])[0];
  }
  double LaplacianVariance(const cv::Mat& bgr) const {
    cv::Mat grey, lap;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    cv::Laplacian(grey, lap, CV_32F);
    cv::Scalar mean, sd;
    cv::meanStdDev(lap, mean, sd);
    return sd[0] * sd[0];
  }
  SynthScene scene_;
  std::vector<cv::Mat> frames_, masks_;
  SynthConditionSchedule schedule_;
};

TEST_F(SynthEffects, BlackAndBlankReplaceTheImage) {
  ASSERT_GT(cv::countNonZero(masks_[0]), 500);
  schedule_.frames[3].black = true;
  const cv::Mat black = Degraded(0, 3);
  double lo, hi;
  cv::minMaxLoc(black.reshape(1), &lo, &hi);
  EXPECT_LE(hi, 8.0);
  EXPECT_LT(cv::mean(black)[0], 3.0);
  schedule_.frames[4].blank = true;
  schedule_.frames[4].blank_event = 0;
  const cv::Mat blank = Degraded(0, 4);
  cv::Scalar mean, sd;
  cv::meanStdDev(blank.reshape(1), mean, sd);
  EXPECT_GT(mean[0], 200.0);
  EXPECT_LT(sd[0], 12.0);
  EXPECT_LT(Detail(blank), 1.5);
}

TEST_F(SynthEffects, SmokeLowersContrastAndDenseSmokeHidesTheOrgan) {
  const double clean = Detail(frames_[0]);
  ASSERT_GT(clean, 1.0);
  schedule_.frames[5].smoke_density = 0.5;
  schedule_.frames[6].smoke_density = 0.95;
  const cv::Mat partial = Degraded(0, 5), dense = Degraded(0, 6);
  EXPECT_LT(Detail(partial), 0.75 * clean);
  EXPECT_LT(Detail(dense), 0.2 * clean);
  EXPECT_GT(cv::mean(dense)[1], cv::mean(frames_[0])[1] + 40);  // grey-white haze
  // Smooth and drifting: the opacity has no fine structure, and it moves between frames.
  const cv::Mat a = SmokeOpacity(5, 10, 30.0, 0.5, cv::Size(160, 128));
  const cv::Mat b = SmokeOpacity(5, 40, 30.0, 0.5, cv::Size(160, 128));
  cv::Mat lap;
  cv::Laplacian(a, lap, CV_32F);
  double lap_max;
  cv::minMaxLoc(cv::abs(lap), nullptr, &lap_max);
  EXPECT_LT(lap_max, 0.05);
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1) / a.total(), 0.01);
}

TEST_F(SynthEffects, BlurBurstLowersLaplacianVariance) {
  schedule_.frames[7].blur_px = 6.0;  // 24 px at 640 px width
  schedule_.frames[7].blur_angle_rad = 0.5;
  EXPECT_LT(LaplacianVariance(Degraded(0, 7)), 0.5 * LaplacianVariance(frames_[0]));
  const cv::Mat k = MotionBlurKernel(15.0, 1.0);
  EXPECT_NEAR(cv::sum(k)[0], 1.0, 1e-5);
}

TEST_F(SynthEffects, ExposureStepsScaleTheImage) {
  schedule_.frames[8].gain = 1.5;
  schedule_.frames[9].gain = 0.6;
  const double mean = cv::mean(frames_[0])[1];
  EXPECT_NEAR(cv::mean(Degraded(0, 8))[1], 1.5 * mean, 0.12 * mean);
  EXPECT_NEAR(cv::mean(Degraded(0, 9))[1], 0.6 * mean, 0.03 * mean);
}

TEST_F(SynthEffects, SpecularsAreSaturatedOnTheOrganAndSlide) {
  schedule_.options.enabled = static_cast<uint32_t>(SynthDegradation::kSpeculars);
  schedule_.options.specular_blobs = 4;
  auto saturated = [](const cv::Mat& bgr) {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    return cv::Mat(grey >= 250);
  };
  const cv::Mat before = saturated(frames_[0]);
  const cv::Mat a = saturated(Degraded(0, 0)), b = saturated(Degraded(0, 30));
  EXPECT_GT(cv::countNonZero(a), cv::countNonZero(before) + 5);
  cv::Mat off_organ = a & ~masks_[0] & ~before;
  EXPECT_EQ(cv::countNonZero(off_organ), 0);
  // Same tissue image, another time: the highlights are elsewhere.
  const cv::Mat moved = (a ^ b) & ~before;
  EXPECT_GT(cv::countNonZero(moved), 5);
}

TEST_F(SynthEffects, OverlayPixelsAreIdenticalAcrossFrames) {
  schedule_.options.enabled = static_cast<uint32_t>(SynthDegradation::kOverlay);
  const cv::Mat a = Degraded(0, 1), b = Degraded(1, 2), c = Degraded(1, 59);
  const std::vector<SynthOverlayBox> boxes = SynthOverlayLayout(160, 128);
  ASSERT_EQ(boxes.size(), 4u);
  for (const auto& box : boxes) {
    SCOPED_TRACE(box.name);
    ASSERT_FALSE(box.rect.empty());
    EXPECT_EQ(cv::norm(a(box.rect), b(box.rect), cv::NORM_INF), 0.0);  // same second of video
    if (box.is_static) { EXPECT_EQ(cv::norm(a(box.rect), c(box.rect), cv::NORM_INF), 0.0); }
    cv::Mat grey;
    cv::cvtColor(a(box.rect), grey, cv::COLOR_BGR2GRAY);
    double lo, hi;
    cv::minMaxLoc(grey, &lo, &hi);
    EXPECT_GT(hi - lo, 150) << "crisp contents";
  }
  const auto clock = std::find_if(boxes.begin(), boxes.end(), [](const SynthOverlayBox& b) { return b.name == "clock"; });
  EXPECT_GT(cv::norm(a(clock->rect), c(clock->rect), cv::NORM_INF), 0.0);  // a second later
  // Outside the boxes, the image is the scene's.
  EXPECT_EQ(cv::norm(a(cv::Rect(40, 40, 80, 48)), frames_[0](cv::Rect(40, 40, 80, 48)), cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace twinlabel
