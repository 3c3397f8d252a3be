#include "assets/synth_degrade.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twinlabel {
namespace {

// SplitMix64: a small generator whose output is the same on every platform (unlike std:: distributions).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  double Gauss() {
    const double u1 = std::max(Uniform(), 1e-300), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  uint64_t state_;
};

// One independent stream per kind (and frame), so that enabling one kind never moves the events of another.
Rng StreamFor(uint32_t seed, SynthDegradation kind, uint64_t salt = 0) {
  return Rng((static_cast<uint64_t>(seed) << 32) ^ (static_cast<uint64_t>(kind) * 0xD6E8FEB86659FD93ull) ^
             (salt * 0xA0761D6478BD642Full) ^ 0x5851F42D4C957F2Dull);
}

double Smooth01(double x) {
  const double t = std::clamp(x, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Events of `duration` (s, possibly drawn per event) inside each window [k * every, (k + 1) * every) of the
// sequence: one per window, inside its middle, clipped to the sequence.
template <typename DrawDuration>
std::vector<SynthDegradeSpan> PeriodicSpans(SynthDegradation kind, double every, DrawDuration draw_duration,
                                            int num_frames, double fps, Rng& rng) {
  std::vector<SynthDegradeSpan> spans;
  const double length_s = num_frames / fps;
  for (int k = 0; k * every < length_s; ++k) {
    const double duration = draw_duration(rng);
    const double margin = 0.1 * every;
    const double room = std::max(0.0, every - duration - 2 * margin);
    const double start = k * every + margin + rng.Uniform() * room;
    SynthDegradeSpan span;
    span.kind = kind;
    span.first = static_cast<int>(std::lround(start * fps));
    span.last = span.first + std::max(1, static_cast<int>(std::lround(duration * fps))) - 1;
    if (span.first >= num_frames) continue;
    span.last = std::min(span.last, num_frames - 1);
    spans.push_back(span);
  }
  return spans;
}

bool Overlaps(const SynthDegradeSpan& a, const SynthDegradeSpan& b, int gap) {
  return a.first <= b.last + gap && b.first <= a.last + gap;
}

}  // namespace

std::vector<SynthDegradation> AllSynthDegradations() {
  std::vector<SynthDegradation> all;
  for (uint32_t bit = 1; bit & kAllSynthDegradations; bit <<= 1) all.push_back(static_cast<SynthDegradation>(bit));
  return all;
}

const char* DegradationName(SynthDegradation kind) {
  switch (kind) {
    case SynthDegradation::kBlack: return "black";
    case SynthDegradation::kBlank: return "blank";
    case SynthDegradation::kSmoke: return "smoke";
    case SynthDegradation::kSpeculars: return "speculars";
    case SynthDegradation::kBlur: return "blur";
    case SynthDegradation::kExposure: return "exposure";
    case SynthDegradation::kFlicker: return "flicker";
    case SynthDegradation::kOverlay: return "overlay";
    case SynthDegradation::kDuplicates: return "duplicates";
    case SynthDegradation::kLeaveView: return "leave-view";
  }
  return "unknown";
}

StatusOr<uint32_t> DegradationsFromNames(const std::string& comma_separated) {
  uint32_t bits = 0;
  size_t begin = 0;
  while (begin <= comma_separated.size()) {
    size_t end = comma_separated.find(',', begin);
    if (end == std::string::npos) end = comma_separated.size();
    std::string name = comma_separated.substr(begin, end - begin);
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t") + 1);
    begin = end + 1;
    if (name.empty()) continue;
    if (name == "all") {
      bits |= kAllSynthDegradations;
      continue;
    }
    if (name == "none") continue;
    bool found = false;
    for (SynthDegradation kind : AllSynthDegradations())
      if (name == DegradationName(kind)) bits |= static_cast<uint32_t>(kind), found = true;
    if (!found) {
      std::string known;
      for (SynthDegradation kind : AllSynthDegradations()) known += std::string(known.empty() ? "" : ", ") + DegradationName(kind);
      return Status::Error("unknown degradation '" + name + "' (use " + known + ", all or none)");
    }
  }
  return bits;
}

std::vector<std::string> DegradationNames(uint32_t bits) {
  std::vector<std::string> names;
  for (SynthDegradation kind : AllSynthDegradations())
    if (bits & static_cast<uint32_t>(kind)) names.push_back(DegradationName(kind));
  return names;
}

std::string SynthDegradeOptions::Problem() const {
  if (enabled & ~kAllSynthDegradations) return "unknown degradation bits";
  auto periodic = [](double every, double max_s, const char* what) -> std::string {
    if (!(every > 0) || every > 1e6) return std::string(what) + ": the period must be positive";
    if (!(max_s > 0) || max_s > 0.8 * every)
      return std::string(what) + ": the duration must be positive and at most 80 % of the period";
    return "";
  };
  for (const std::string& why : {periodic(black_every_s, black_s, "black"), periodic(blank_every_s, blank_s, "blank"),
                                 periodic(smoke_every_s, smoke_max_s, "smoke"), periodic(blur_every_s, blur_max_s, "blur"),
                                 periodic(exposure_every_s, exposure_max_s, "exposure"),
                                 periodic(leave_every_s, 2 * leave_ramp_s + leave_max_s, "leave-view")})
    if (!why.empty()) return why;
  if (!(smoke_min_s > 0) || smoke_min_s > smoke_max_s) return "smoke: minimum duration must be in (0, maximum]";
  if (!(blur_min_s > 0) || blur_min_s > blur_max_s) return "blur: minimum duration must be in (0, maximum]";
  if (!(exposure_min_s > 0) || exposure_min_s > exposure_max_s) return "exposure: minimum duration must be in (0, maximum]";
  if (!(leave_min_s > 0) || leave_min_s > leave_max_s || !(leave_ramp_s > 0)) return "leave-view: bad durations";
  if (!(blur_min_px >= 1) || blur_min_px > blur_max_px || blur_max_px > 200) return "blur: kernel length must be 1-200 px";
  if (!(exposure_low > 0) || !(exposure_high > 0) || exposure_low > 10 || exposure_high > 10) return "exposure gains must be in (0, 10]";
  if (!(flicker >= 0) || flicker > 0.5) return "flicker must be in [0, 0.5]";
  if (!(duplicates_per_s >= 0) || duplicates_per_s > 100) return "duplicates per second must be in [0, 100]";
  if (!(leave_angle_rad > 0) || leave_angle_rad > 1.6) return "leave-view angle must be in (0, 1.6] rad";
  if (specular_blobs < 0 || specular_blobs > 32) return "specular blobs must be 0-32";
  if (!(min_visible_fraction >= 0) || min_visible_fraction >= 1) return "minimum visible fraction must be in [0, 1)";
  if (!(dense_smoke > 0) || dense_smoke > 1) return "dense smoke density must be in (0, 1]";
  return "";
}

nlohmann::json DegradeOptionsToJson(const SynthDegradeOptions& o) {
  return {{"enabled", DegradationNames(o.enabled)},
          {"black", {{"every_s", o.black_every_s}, {"duration_s", o.black_s}}},
          {"blank", {{"every_s", o.blank_every_s}, {"duration_s", o.blank_s}}},
          {"smoke", {{"every_s", o.smoke_every_s}, {"min_s", o.smoke_min_s}, {"max_s", o.smoke_max_s}, {"dense", o.dense_smoke}}},
          {"speculars", {{"blobs", o.specular_blobs}}},
          {"blur", {{"every_s", o.blur_every_s}, {"min_s", o.blur_min_s}, {"max_s", o.blur_max_s},
                    {"min_px_at_640", o.blur_min_px}, {"max_px_at_640", o.blur_max_px}}},
          {"exposure", {{"every_s", o.exposure_every_s}, {"min_s", o.exposure_min_s}, {"max_s", o.exposure_max_s},
                        {"low_gain", o.exposure_low}, {"high_gain", o.exposure_high}}},
          {"flicker", {{"relative_sigma", o.flicker}}},
          {"duplicates", {{"per_s", o.duplicates_per_s}}},
          {"leave_view", {{"every_s", o.leave_every_s}, {"ramp_s", o.leave_ramp_s}, {"min_away_s", o.leave_min_s},
                          {"max_away_s", o.leave_max_s}, {"angle_rad", o.leave_angle_rad}}},
          {"min_visible_fraction", o.min_visible_fraction}};
}

SynthConditionSchedule MakeDegradeSchedule(const SynthDegradeOptions& options, int num_frames, double fps,
                                           uint32_t seed, int image_width) {
  if (const std::string why = options.Problem(); !why.empty())
    throw std::invalid_argument("SynthDegradeOptions: " + why);
  if (num_frames < 0 || !(fps > 0) || image_width < 1)
    throw std::invalid_argument("MakeDegradeSchedule: bad frame count, fps or width");
  SynthConditionSchedule s;
  s.options = options;
  s.seed = seed;
  s.fps = fps;
  s.frames.resize(num_frames);
  for (int i = 0; i < num_frames; ++i) s.frames[i].shown_frame = i;
  const SynthDegradeOptions& o = options;
  auto fixed = [](double d) { return [d](Rng&) { return d; }; };
  auto range = [](double lo, double hi) { return [lo, hi](Rng& r) { return r.Uniform(lo, hi); }; };

  std::vector<SynthDegradeSpan> black;
  if (o.Has(SynthDegradation::kBlack)) {
    Rng rng = StreamFor(seed, SynthDegradation::kBlack);
    black = PeriodicSpans(SynthDegradation::kBlack, o.black_every_s, fixed(o.black_s), num_frames, fps, rng);
    for (const auto& span : black)
      for (int i = span.first; i <= span.last; ++i) s.frames[i].black = true;
    s.spans.insert(s.spans.end(), black.begin(), black.end());
  }
  if (o.Has(SynthDegradation::kBlank)) {
    Rng rng = StreamFor(seed, SynthDegradation::kBlank);
    const int gap = static_cast<int>(std::lround(0.5 * fps));
    for (SynthDegradeSpan span : PeriodicSpans(SynthDegradation::kBlank, o.blank_every_s, fixed(o.blank_s), num_frames, fps, rng)) {
      // Never on top of (or right beside) a black gap: move after it, or drop when that collides again.
      for (const auto& b : black)
        if (Overlaps(span, b, gap)) {
          const int length = span.last - span.first;
          span.first = b.last + gap + 1;
          span.last = span.first + length;
          break;
        }
      if (span.first >= num_frames) continue;
      span.last = std::min(span.last, num_frames - 1);
      if (std::any_of(black.begin(), black.end(), [&](const SynthDegradeSpan& b) { return Overlaps(span, b, 0); })) continue;
      const int event = static_cast<int>(s.spans.size());
      for (int i = span.first; i <= span.last; ++i) s.frames[i].blank = true, s.frames[i].blank_event = event;
      s.spans.push_back(span);
    }
  }
  if (o.Has(SynthDegradation::kSmoke)) {
    Rng rng = StreamFor(seed, SynthDegradation::kSmoke);
    const bool dense_first = rng.Uniform() < 0.5;
    auto spans = PeriodicSpans(SynthDegradation::kSmoke, o.smoke_every_s, range(o.smoke_min_s, o.smoke_max_s), num_frames, fps, rng);
    for (size_t k = 0; k < spans.size(); ++k) {
      SynthDegradeSpan& span = spans[k];
      span.peak = ((k % 2 == 0) == dense_first) ? rng.Uniform(0.9, 1.0) : rng.Uniform(0.3, 0.7);
      const double ramp = std::min(0.6 * fps, 0.5 * (span.last - span.first + 1));
      for (int i = span.first; i <= span.last; ++i) {
        const double in = (i - span.first + 1) / ramp, out = (span.last - i + 1) / ramp;
        s.frames[i].smoke_density = span.peak * Smooth01(std::min(in, out));
      }
      s.spans.push_back(span);
    }
  }
  if (o.Has(SynthDegradation::kBlur)) {
    Rng rng = StreamFor(seed, SynthDegradation::kBlur);
    const double scale = image_width / 640.0;
    for (SynthDegradeSpan span : PeriodicSpans(SynthDegradation::kBlur, o.blur_every_s, range(o.blur_min_s, o.blur_max_s), num_frames, fps, rng)) {
      span.peak = std::max(1.0, scale * rng.Uniform(o.blur_min_px, o.blur_max_px));
      const double angle = rng.Uniform(0, M_PI), wobble = rng.Uniform(0, 2 * M_PI);
      const int length = span.last - span.first + 1;
      for (int i = span.first; i <= span.last; ++i) {
        const double u = (i - span.first + 0.5) / length;
        s.frames[i].blur_px = span.peak * (0.6 + 0.4 * std::sin(M_PI * u));
        s.frames[i].blur_angle_rad = angle + 0.15 * std::sin(6 * M_PI * u + wobble);
      }
      s.spans.push_back(span);
    }
  }
  if (o.Has(SynthDegradation::kExposure)) {
    Rng rng = StreamFor(seed, SynthDegradation::kExposure);
    const bool low_first = rng.Uniform() < 0.5;
    auto spans = PeriodicSpans(SynthDegradation::kExposure, o.exposure_every_s, range(o.exposure_min_s, o.exposure_max_s), num_frames, fps, rng);
    for (size_t k = 0; k < spans.size(); ++k) {
      spans[k].peak = ((k % 2 == 0) == low_first) ? o.exposure_low : o.exposure_high;
      for (int i = spans[k].first; i <= spans[k].last; ++i) s.frames[i].gain = spans[k].peak, s.frames[i].exposure_step = true;
      s.spans.push_back(spans[k]);
    }
  }
  if (o.Has(SynthDegradation::kFlicker) && o.flicker > 0)
    for (int i = 0; i < num_frames; ++i) {
      Rng rng = StreamFor(seed, SynthDegradation::kFlicker, static_cast<uint64_t>(i) + 1);
      s.frames[i].gain *= 1.0 + o.flicker * std::clamp(rng.Gauss(), -2.5, 2.5);
    }
  if (o.Has(SynthDegradation::kDuplicates)) {
    Rng rng = StreamFor(seed, SynthDegradation::kDuplicates);
    const double p = std::min(0.5, o.duplicates_per_s / fps);
    for (int i = 1; i < num_frames; ++i) {
      const bool draw = rng.Uniform() < p;  // drawn for every frame: the pattern does not shift
      if (draw && !s.frames[i - 1].duplicate) {
        s.frames[i].duplicate = true;
        s.frames[i].shown_frame = i - 1;
        s.spans.push_back({SynthDegradation::kDuplicates, i, i, 1.0});
      }
    }
  }
  if (o.Has(SynthDegradation::kLeaveView)) {
    Rng rng = StreamFor(seed, SynthDegradation::kLeaveView);
    auto away = range(o.leave_min_s, o.leave_max_s);
    auto total = [&](Rng& r) { return 2 * o.leave_ramp_s + away(r); };
    for (SynthDegradeSpan span : PeriodicSpans(SynthDegradation::kLeaveView, o.leave_every_s, total, num_frames, fps, rng)) {
      // Mostly a horizontal pan (axis near the camera's y), either way.
      const double phi = M_PI / 2 + rng.Uniform(-0.6, 0.6);
      const double sign = rng.Uniform() < 0.5 ? -1.0 : 1.0;
      const Eigen::Vector2d axis(std::cos(phi), std::sin(phi));
      span.peak = o.leave_angle_rad;
      const double ramp = std::max(1.0, o.leave_ramp_s * fps);
      for (int i = span.first; i <= span.last; ++i) {
        const double in = (i - span.first + 1) / ramp, out = (span.last - i + 1) / ramp;
        s.frames[i].pan_rad = sign * o.leave_angle_rad * Smooth01(std::min(in, out));
        s.frames[i].pan_axis = axis;
      }
      s.spans.push_back(span);
    }
  }
  return s;
}

}  // namespace twinlabel
