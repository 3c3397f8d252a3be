#include "assets/synth_overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace twinlabel {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kBoxColour(18, 18, 18);
const cv::Scalar kEdgeColour(96, 96, 96);
const cv::Scalar kTextColour(235, 235, 235);
const cv::Scalar kRecColour(40, 40, 225);

struct Style {
  double font_scale;
  int thickness;
  int pad;
  int margin;
};

Style StyleFor(int height) {
  const double s = height / 512.0;
  return {std::max(0.28, 0.5 * s), 1, std::max(2, static_cast<int>(std::lround(5 * s))),
          std::max(2, static_cast<int>(std::lround(8 * s)))};
}

cv::Size TextBox(const std::string& text, const Style& st) {
  int baseline = 0;
  const cv::Size t = cv::getTextSize(text, kFont, st.font_scale, st.thickness, &baseline);
  return {t.width + 2 * st.pad, t.height + baseline + 2 * st.pad};
}

const char* kTitle = "CAM 1  HD  WL";
const char* kClockTemplate = "88:88:88";
const char* kStatus = "REC";

void DrawBox(cv::Mat& bgr, const cv::Rect& r) {
  cv::rectangle(bgr, r, kBoxColour, cv::FILLED, cv::LINE_8);
  cv::rectangle(bgr, r, kEdgeColour, 1, cv::LINE_8);
}

void DrawText(cv::Mat& bgr, const cv::Rect& box, const std::string& text, const Style& st, int x_offset = 0) {
  int baseline = 0;
  cv::getTextSize(text, kFont, st.font_scale, st.thickness, &baseline);
  const cv::Point origin(box.x + st.pad + x_offset, box.y + box.height - st.pad - baseline);
  cv::putText(bgr, text, origin, kFont, st.font_scale, kTextColour, st.thickness, cv::LINE_AA);
}

}  // namespace

std::vector<SynthOverlayBox> SynthOverlayLayout(int width, int height) {
  const Style st = StyleFor(height);
  const cv::Size title = TextBox(kTitle, st), clock = TextBox(kClockTemplate, st);
  const cv::Size status(TextBox(kStatus, st).width + title.height, title.height);  // a dot before the text
  const cv::Size icon(static_cast<int>(std::lround(1.6 * title.height)), title.height);
  const int m = st.margin;
  std::vector<SynthOverlayBox> boxes = {
      {"title", cv::Rect(m, m, title.width, title.height), true},
      {"clock", cv::Rect(width - m - clock.width, m, clock.width, clock.height), false},
      {"icon", cv::Rect(m, height - m - icon.height, icon.width, icon.height), true},
      {"status", cv::Rect(width - m - status.width, height - m - status.height, status.width, status.height), true}};
  const cv::Rect image(0, 0, width, height);
  for (auto& b : boxes) b.rect &= image;
  return boxes;
}

void DrawSynthOverlay(int index, double fps, uint32_t seed, cv::Mat& bgr) {
  const Style st = StyleFor(bgr.rows);
  const int start_s = 8 * 3600 + static_cast<int>(seed % 28800u);  // between 08:00:00 and 16:00:00
  const int now_s = start_s + static_cast<int>(std::floor(index / std::max(fps, 1e-9)));
  char clock[16];
  std::snprintf(clock, sizeof(clock), "%02d:%02d:%02d", (now_s / 3600) % 24, (now_s / 60) % 60, now_s % 60);
  for (const SynthOverlayBox& b : SynthOverlayLayout(bgr.cols, bgr.rows)) {
    if (b.rect.empty()) continue;
    DrawBox(bgr, b.rect);
    if (b.name == "title") {
      DrawText(bgr, b.rect, kTitle, st);
    } else if (b.name == "clock") {
      DrawText(bgr, b.rect, clock, st);
    } else if (b.name == "status") {
      const int r = std::max(1, b.rect.height / 4);
      cv::circle(bgr, cv::Point(b.rect.x + b.rect.height / 2, b.rect.y + b.rect.height / 2), r, kRecColour, cv::FILLED,
                 cv::LINE_AA);
      DrawText(bgr, b.rect, kStatus, st, b.rect.height - st.pad);
    } else if (b.name == "icon") {
      // A camera symbol: body and lens cone.
      const int h = b.rect.height, w = b.rect.width;
      const cv::Rect body(b.rect.x + w / 6, b.rect.y + h / 4, w / 2, h / 2);
      cv::rectangle(bgr, body, kTextColour, cv::FILLED, cv::LINE_8);
      const std::vector<cv::Point> cone = {{body.x + body.width, b.rect.y + h / 2},
                                           {b.rect.x + w - w / 8, b.rect.y + h / 5},
                                           {b.rect.x + w - w / 8, b.rect.y + h - h / 5}};
      cv::fillConvexPoly(bgr, cone, kTextColour, cv::LINE_8);
    }
  }
}

}  // namespace twinlabel
