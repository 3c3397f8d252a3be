#include "assets/synth_effects.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "assets/synth_overlay.h"

namespace twinlabel {
namespace {

uint64_t Mix(uint64_t h) {
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 32;
  return h;
}

// A hash of (seed, a, b, salt) as a number in [0, 1).
double Hash01(uint32_t seed, int64_t a, int64_t b, uint64_t salt) {
  const uint64_t h = Mix((static_cast<uint64_t>(seed) << 32) ^ Mix(static_cast<uint64_t>(a) * 0x9E3779B97F4A7C15ull ^
                                                                    Mix(static_cast<uint64_t>(b) + salt * 0xD1B54A32D192ED03ull)));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

uint64_t RngSeed(uint32_t seed, int index, int view, uint64_t salt) {
  return Mix((static_cast<uint64_t>(seed) << 20) ^ (static_cast<uint64_t>(index) << 2) ^ static_cast<uint64_t>(view) ^
             (salt << 52)) | 1;
}

double Smooth01(double x) {
  const double t = std::clamp(x, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Smooth value noise in [0, 1] with a lattice of unit spacing.
double ValueNoise(double x, double y, uint32_t seed, uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double u = Smooth01(x - fx), v = Smooth01(y - fy);
  const double a = Hash01(seed, ix, iy, salt), b = Hash01(seed, ix + 1, iy, salt);
  const double c = Hash01(seed, ix, iy + 1, salt), d = Hash01(seed, ix + 1, iy + 1, salt);
  return (a + (b - a) * u) * (1 - v) + (c + (d - c) * u) * v;
}

// Smoke opacity and brightness at low resolution, then resized to the image: two drifting octaves of value
// noise; the scope's light makes the haze brightest at the image centre.
void SmokeFields(uint32_t seed, int index, double fps, double density, cv::Size size, cv::Mat* opacity,
                 cv::Mat* brightness) {
  const double w = size.width, h = size.height, t = index / fps;
  const int step = std::max(2, size.width / 48);
  const int gw = size.width / step + 2, gh = size.height / step + 2;
  cv::Mat a(gh, gw, CV_32FC1), l(gh, gw, CV_32FC1);
  const double heading = 2 * M_PI * Hash01(seed, 17, 0, 1);
  const double v0x = 0.05 * w * std::cos(heading), v0y = 0.05 * w * std::sin(heading);
  const double v1x = 0.08 * w * std::cos(heading + 0.7), v1y = 0.08 * w * std::sin(heading + 0.7);
  const double s0 = 0.35 * w, s1 = 0.15 * w;
  const double half_diag2 = 0.25 * (w * w + h * h);
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      const double x = gx * step, y = gy * step;
      const double n = 0.65 * ValueNoise((x - v0x * t) / s0, (y - v0y * t) / s0, seed, 2) +
                       0.35 * ValueNoise((x - v1x * t) / s1, (y - v1y * t) / s1, seed, 3);
      const double r2 = ((x - 0.5 * w) * (x - 0.5 * w) + (y - 0.5 * h) * (y - 0.5 * h)) / half_diag2;
      a.at<float>(gy, gx) = static_cast<float>(std::pow(density, 0.6 + 0.8 * n));
      l.at<float>(gy, gx) = static_cast<float>((1.0 - 0.3 * r2) * (0.9 + 0.1 * n));
    }
  cv::resize(a, *opacity, size, 0, 0, cv::INTER_CUBIC);
  cv::resize(l, *brightness, size, 0, 0, cv::INTER_CUBIC);
}

void ApplySmoke(uint32_t seed, int index, double fps, double density, cv::Mat& bgr) {
  cv::Mat opacity, brightness;
  SmokeFields(seed, index, fps, density, bgr.size(), &opacity, &brightness);
  const float base[3] = {204.f, 211.f, 217.f};  // grey-white, faintly warm (BGR)
  for (int y = 0; y < bgr.rows; ++y) {
    cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    const float* a = opacity.ptr<float>(y);
    const float* l = brightness.ptr<float>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float alpha = std::clamp(a[x], 0.f, 1.f);
      for (int c = 0; c < 3; ++c) p[x][c] = cv::saturate_cast<uint8_t>((1.f - alpha) * p[x][c] + alpha * base[c] * l[x]);
    }
  }
}

// Elliptical, saturated highlights with soft edges that wander over the organ's image region on their own
// paths (they slide over the texture), growing and shrinking; only where the twin is the nearest surface.
void ApplySpeculars(uint32_t seed, int index, double fps, int blobs, const cv::Mat& twin_mask, cv::Mat& bgr) {
  if (twin_mask.empty() || blobs <= 0) return;
  // The organ's body without its thin vessels decides where the highlights wander.
  cv::Mat body;
  cv::erode(twin_mask, body, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  cv::Moments m = cv::moments(body, true);
  if (m.m00 < 30) m = cv::moments(twin_mask, true);
  if (m.m00 < 30) return;
  const double cx = m.m10 / m.m00, cy = m.m01 / m.m00;
  const double sx = std::sqrt(std::max(m.mu20 / m.m00, 1.0)), sy = std::sqrt(std::max(m.mu02 / m.m00, 1.0));
  const double t = index / fps, size = std::min(bgr.cols, bgr.rows);
  for (int b = 0; b < blobs; ++b) {
    auto u = [&](int k) { return Hash01(seed, b, k, 11); };
    // Each highlight grows and shrinks (appears and vanishes) but its core is always saturated.
    const double envelope = Smooth01(0.6 + 1.2 * std::sin(2 * M_PI * (0.05 + 0.1 * u(8)) * t + 2 * M_PI * u(9)));
    if (envelope < 0.15) continue;
    const double ra = std::max(1.5, envelope * size * (0.015 + 0.02 * u(0))), rb = std::max(1.0, ra * (0.35 + 0.35 * u(1)));
    const double px = cx + 0.9 * sx * std::sin(2 * M_PI * (0.12 + 0.18 * u(2)) * t + 2 * M_PI * u(3));
    const double py = cy + 0.9 * sy * std::sin(2 * M_PI * (0.10 + 0.15 * u(4)) * t + 2 * M_PI * u(5));
    const double theta = M_PI * u(6) + 0.4 * std::sin(2 * M_PI * 0.1 * t + 2 * M_PI * u(7));
    const double ct = std::cos(theta), st = std::sin(theta);
    const int reach = static_cast<int>(std::ceil(3.5 * ra));
    const int x0 = std::max(0, static_cast<int>(px) - reach), x1 = std::min(bgr.cols - 1, static_cast<int>(px) + reach);
    const int y0 = std::max(0, static_cast<int>(py) - reach), y1 = std::min(bgr.rows - 1, static_cast<int>(py) + reach);
    for (int y = y0; y <= y1; ++y) {
      cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
      const uint8_t* mask = twin_mask.ptr<uint8_t>(y);
      for (int x = x0; x <= x1; ++x) {
        if (mask[x] == 0) continue;
        const double dx = x - px, dy = y - py;
        const double a = (ct * dx + st * dy) / ra, c = (-st * dx + ct * dy) / rb;
        const double s = std::min(1.0, 1.6 * std::exp(-0.5 * (a * a + c * c)));
        if (s < 0.004) continue;
        for (int k = 0; k < 3; ++k) p[x][k] = cv::saturate_cast<uint8_t>(p[x][k] + (255.0 - p[x][k]) * s);
      }
    }
  }
}

void FillBlack(uint32_t seed, int index, int view, cv::Mat& bgr) {
  cv::Mat noise(bgr.size(), CV_32FC3);
  cv::RNG rng(RngSeed(seed, index, view, 1));
  rng.fill(noise, cv::RNG::NORMAL, 1.5, 1.2);
  noise.convertTo(bgr, CV_8UC3);
}

// A washed-out, nearly uniform light frame (gauze in front of the lens): a per-event warm white, a faint
// gradient and sensor noise.
void FillBlank(uint32_t seed, int index, int view, int event, cv::Mat& bgr) {
  const double jitter = 12 * Hash01(seed, event, 0, 21) - 6;
  const double tilt = Hash01(seed, event, 1, 21) * 2 * M_PI;
  const float base[3] = {static_cast<float>(222 + jitter), static_cast<float>(231 + 0.5 * jitter), 238.f};
  cv::Mat noise(bgr.size(), CV_32FC3);
  cv::RNG rng(RngSeed(seed, index, view, 2));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.2);
  const float w = static_cast<float>(bgr.cols), h = static_cast<float>(bgr.rows);
  const float inv_half_diag2 = 4.f / (w * w + h * h), inv_half_diag = std::sqrt(inv_half_diag2);
  const float tx = static_cast<float>(0.03 * std::cos(tilt)) * inv_half_diag;
  const float ty = static_cast<float>(0.03 * std::sin(tilt)) * inv_half_diag;
  for (int y = 0; y < bgr.rows; ++y) {
    cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3f* n = noise.ptr<cv::Vec3f>(y);
    const float dy = y - 0.5f * h;
    for (int x = 0; x < bgr.cols; ++x) {
      const float dx = x - 0.5f * w;
      const float shade = 1.f - 0.05f * (dx * dx + dy * dy) * inv_half_diag2 + tx * dx + ty * dy;
      for (int c = 0; c < 3; ++c) p[x][c] = cv::saturate_cast<uint8_t>(base[c] * shade + n[x][c]);
    }
  }
}

}  // namespace

cv::Mat SmokeOpacity(uint32_t seed, int index, double fps, double density, cv::Size size) {
  cv::Mat opacity, brightness;
  SmokeFields(seed, index, fps, density, size, &opacity, &brightness);
  return opacity;
}

cv::Mat MotionBlurKernel(double length_px, double angle_rad) {
  const double length = std::max(1.0, length_px);
  const int half = static_cast<int>(std::ceil(0.5 * length)) + 1;
  cv::Mat k = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32FC1);
  const int samples = std::max(8, static_cast<int>(std::ceil(4 * length)));
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  for (int i = 0; i < samples; ++i) {
    const double u = length * ((i + 0.5) / samples - 0.5);
    const double x = half + u * c, y = half + u * s;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    k.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    k.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    k.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    k.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  k /= cv::sum(k)[0];
  return k;
}

void ApplyDegradations(const SynthConditionSchedule& schedule, int index, const cv::Mat& twin_mask, cv::Mat& bgr,
                       int view) {
  if (index < 0 || index >= static_cast<int>(schedule.frames.size()) || bgr.empty()) return;
  const SynthFrameDegrade& f = schedule.frames[index];
  const SynthDegradeOptions& o = schedule.options;
  const uint32_t seed = schedule.seed;
  if (f.black) {
    FillBlack(seed, index, view, bgr);
  } else if (f.blank) {
    FillBlank(seed, index, view, f.blank_event, bgr);
  } else {
    if (o.Has(SynthDegradation::kSpeculars)) ApplySpeculars(seed, index, schedule.fps, o.specular_blobs, twin_mask, bgr);
    if (f.smoke_density > 0) ApplySmoke(seed, index, schedule.fps, f.smoke_density, bgr);
    if (f.blur_px >= 1.0) {
      cv::Mat blurred;
      cv::filter2D(bgr, blurred, -1, MotionBlurKernel(f.blur_px, f.blur_angle_rad), cv::Point(-1, -1), 0,
                   cv::BORDER_REFLECT_101);
      bgr = blurred;
    }
    if (f.gain != 1.0) bgr.convertTo(bgr, -1, f.gain, 0);
  }
  if (o.Has(SynthDegradation::kOverlay)) DrawSynthOverlay(index, schedule.fps, seed, bgr);
}

}  // namespace twinlabel
