#include "labelling/anomaly_detection.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

namespace twinlabel {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr double kHardSeverity = 1e6;

struct NamedType {
  AnomalyType type;
  const char* name;
};

constexpr NamedType kTypeNames[] = {
    {AnomalyType::kDegenerate, "degenerate"},
    {AnomalyType::kAbruptTranslation, "abrupt_translation"},
    {AnomalyType::kAbruptRotation, "abrupt_rotation"},
    {AnomalyType::kBehindCamera, "behind_camera"},
    {AnomalyType::kDepthOutOfRange, "depth_out_of_range"},
    {AnomalyType::kOutsideImage, "outside_image"},
    {AnomalyType::kOutsideBox, "outside_box"},
    {AnomalyType::kWeakTracking, "weak_tracking"},
    {AnomalyType::kTrackDisagreement, "track_disagreement"},
    {AnomalyType::kKeyframeMismatch, "keyframe_mismatch"},
    {AnomalyType::kGap, "gap"},
    {AnomalyType::kBlackFrames, "black_frames"},
    {AnomalyType::kBlankFrames, "blank_frames"},
    {AnomalyType::kOverexposed, "overexposed"},
    {AnomalyType::kUnderexposed, "underexposed"},
    {AnomalyType::kBlurred, "blurred"},
    {AnomalyType::kSmoke, "smoke"},
    {AnomalyType::kDuplicatedFrames, "duplicated_frames"},
    {AnomalyType::kSceneCut, "scene_cut"},
    {AnomalyType::kInterpolatedSpan, "interpolated_span"},
    {AnomalyType::kTrackingGap, "tracking_gap"},
    {AnomalyType::kLowConfidence, "low_confidence"},
};

struct TypeText {
  const char* name;
  const char* label;
  const char* description;
};

constexpr TypeText kTypeTexts[] = {
    {"degenerate", "degenerate pose", "NaN/inf values or a rotation that is not orthonormal"},
    {"abrupt_translation", "abrupt translation", "a frame-to-frame step far beyond the sequence's own steps"},
    {"abrupt_rotation", "abrupt rotation", "a frame-to-frame turn far beyond the sequence's own turns"},
    {"behind_camera", "behind camera", "the twin's centroid at z <= 0"},
    {"depth_out_of_range", "depth out of range", "the twin's centroid outside the configured depth range"},
    {"outside_image", "outside image", "the twin's centroid projects well outside the image"},
    {"outside_box", "outside box", "the twin's centroid outside the configured workspace box"},
    {"weak_tracking", "weak tracking", "few inliers, a high reprojection error or little of the twin visible"},
    {"track_disagreement", "track disagreement", "forward and backward tracks still disagree after fusion"},
    {"keyframe_mismatch", "keyframe mismatch", "a keyframe inconsistent with every track arriving at it"},
    {"gap", "gap", "frames without a pose inside a tracked range"},
    {"black_frames", "black frames", "the image is (almost) all black: scope out or dropped feed; no label"},
    {"blank_frames", "blank frames", "a near-uniform image (out of body, lens on tissue or gauze); no label"},
    {"overexposed", "overexposed", "a large share of saturated pixels"},
    {"underexposed", "underexposed", "much darker than the sequence's median frame"},
    {"blurred", "blurred", "sharpness far below the sequence's median (motion or focus blur)"},
    {"smoke", "smoke / haze", "low contrast and low sharpness against the sequence's medians (dense smoke)"},
    {"duplicated_frames", "duplicated frames", "the recorder repeated the previous frame"},
    {"scene_cut", "scene cut", "a jump in appearance from the previous frame (cut, splice, scope swap)"},
    {"interpolated_span", "interpolated span", "a long run of interpolated poses: no image evidence for them"},
    {"tracking_gap", "tracking gap", "tracking gave no pose here (no content, organ not found, or not reached)"},
    {"low_confidence", "low confidence", "a run of tracked poses under the confidence threshold"},
};

bool IsDegenerate(const PoseSample& s, double tol) {
  if (!s.R.allFinite() || !s.t.allFinite()) return true;
  const double ortho = (s.R.transpose() * s.R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return ortho > tol || std::abs(s.R.determinant() - 1.0) > tol;
}

// Angle (deg) of Ra^T Rb for rotation matrices that are (nearly) orthonormal.
double AngleDeg(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb) {
  const double c = std::clamp(((Ra.transpose() * Rb).trace() - 1.0) * 0.5, -1.0, 1.0);
  return std::acos(c) * kRadToDeg;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
  return v[mid];
}

// Threshold of the relative rule: median + k * 1.4826 * MAD.
double RobustThreshold(const std::vector<double>& v, double k) {
  const double med = Median(v);
  std::vector<double> dev(v.size());
  for (size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - med);
  return med + k * 1.4826 * Median(dev);
}

class FlagCollector {
 public:
  void Add(AnomalyType type, int64_t first, int64_t last, double severity, double value) {
    raw_[type].push_back({type, first, last, severity, value});
  }

  std::vector<AnomalyFlag> Merge(int64_t merge_gap) {
    std::vector<AnomalyFlag> out;
    for (auto& [type, flags] : raw_) {
      std::sort(flags.begin(), flags.end(), [](const AnomalyFlag& a, const AnomalyFlag& b) { return a.first < b.first; });
      AnomalyFlag cur = flags.front();
      for (size_t i = 1; i < flags.size(); ++i) {
        const AnomalyFlag& f = flags[i];
        if (f.first <= cur.last + merge_gap) {
          cur.last = std::max(cur.last, f.last);
          if (f.severity > cur.severity) {
            cur.severity = f.severity;
            cur.value = f.value;
          }
        } else {
          out.push_back(cur);
          cur = f;
        }
      }
      out.push_back(cur);
    }
    std::sort(out.begin(), out.end(), [](const AnomalyFlag& a, const AnomalyFlag& b) {
      return a.first != b.first ? a.first < b.first : a.type < b.type;
    });
    return out;
  }

 private:
  std::map<AnomalyType, std::vector<AnomalyFlag>> raw_;
};

void DetectAbrupt(const std::vector<const PoseSample*>& valid, const AnomalyOptions& o, FlagCollector& flags) {
  if (valid.size() < 2) return;
  std::vector<double> dt, dr;
  for (size_t i = 1; i < valid.size(); ++i) {
    const double frames = static_cast<double>(valid[i]->frame - valid[i - 1]->frame);
    dt.push_back((valid[i]->t - valid[i - 1]->t).norm() / frames);
    dr.push_back(AngleDeg(valid[i - 1]->R, valid[i]->R) / frames);
  }
  const double t_rel = std::max(RobustThreshold(dt, o.robust_k), o.translation_floor_mm);
  const double r_rel = std::max(RobustThreshold(dr, o.robust_k), o.rotation_floor_deg);
  for (size_t i = 0; i < dt.size(); ++i) {
    const int64_t frame = valid[i + 1]->frame;
    const double t_thr = std::min(t_rel, o.translation_cap_mm);
    const double r_thr = std::min(r_rel, o.rotation_cap_deg);
    if (dt[i] > t_thr) flags.Add(AnomalyType::kAbruptTranslation, frame, frame, dt[i] / t_thr, dt[i]);
    if (dr[i] > r_thr) flags.Add(AnomalyType::kAbruptRotation, frame, frame, dr[i] / r_thr, dr[i]);
  }
}

void DetectWorkspace(const PoseSample& s, const Eigen::Vector3d& centroid, const CameraModel& camera,
                     const AnomalyOptions& o, FlagCollector& flags) {
  const Eigen::Vector3d c = s.R * centroid + s.t;
  if (c.z() <= 0) {
    flags.Add(AnomalyType::kBehindCamera, s.frame, s.frame, kHardSeverity, c.z());
    return;
  }
  if (c.z() < o.min_depth_mm) flags.Add(AnomalyType::kDepthOutOfRange, s.frame, s.frame, o.min_depth_mm / c.z(), c.z());
  if (c.z() > o.max_depth_mm) flags.Add(AnomalyType::kDepthOutOfRange, s.frame, s.frame, c.z() / o.max_depth_mm, c.z());
  if (camera.width > 0 && camera.height > 0) {
    const Eigen::Vector2d uv = camera.ProjectPinhole(c);
    const double mx = o.image_margin * camera.width, my = o.image_margin * camera.height;
    // Distance (px) outside the allowed region, normalised by the image size for the severity.
    const double ox = std::max({-mx - uv.x(), uv.x() - (camera.width - 1 + mx), 0.0});
    const double oy = std::max({-my - uv.y(), uv.y() - (camera.height - 1 + my), 0.0});
    if (ox > 0 || oy > 0) {
      const double out = std::max(ox / camera.width, oy / camera.height);
      flags.Add(AnomalyType::kOutsideImage, s.frame, s.frame, 1.0 + out / std::max(o.image_margin, 1e-3),
                std::hypot(ox, oy));
    }
  }
  if (o.box_min && o.box_max) {
    const Eigen::Vector3d below = (*o.box_min - c).cwiseMax(0.0), above = (c - *o.box_max).cwiseMax(0.0);
    const double d = (below + above).norm();
    if (d > 0) flags.Add(AnomalyType::kOutsideBox, s.frame, s.frame, 1.0 + d / 10.0, d);
  }
}

void DetectWeak(const PoseSample& s, const AnomalyOptions& o, FlagCollector& flags) {
  if (!s.is_tracked || s.is_keyframe) return;
  double worst = 0.0;
  if (s.inliers >= 0) worst = std::max(worst, o.min_inliers / std::max(s.inliers, 1e-9));
  if (s.reprojection_px >= 0) worst = std::max(worst, s.reprojection_px / o.max_reprojection_px);
  if (s.visible_fraction >= 0) worst = std::max(worst, o.min_visible_fraction / std::max(s.visible_fraction, 1e-9));
  if (worst > 1.0) flags.Add(AnomalyType::kWeakTracking, s.frame, s.frame, std::min(worst, kHardSeverity), worst);
}

void DetectDisagreement(const PoseSample& s, const AnomalyOptions& o, FlagCollector& flags) {
  if (!s.forward_R || !s.backward_R || !s.forward_t || !s.backward_t) {
    if (s.is_keyframe || !(s.disagreement_mm >= 0)) return;
    const double sev = s.disagreement_mm / o.disagreement_mm;
    if (sev > 1.0) flags.Add(AnomalyType::kTrackDisagreement, s.frame, s.frame, sev, s.disagreement_mm);
    return;
  }
  const double dt = (*s.forward_t - *s.backward_t).norm();
  const double dr = AngleDeg(*s.forward_R, *s.backward_R);
  const double sev = std::max(dt / o.disagreement_mm, dr / o.disagreement_deg);
  if (sev > 1.0) {
    if (s.is_keyframe) return;  // at a keyframe the two tracks are its arrivals: judged by the keyframe check
    flags.Add(AnomalyType::kTrackDisagreement, s.frame, s.frame, sev, dt);
  }
}

// Keyframe mismatch over the keyframes in frame order. A keyframe is flagged when every track arriving at it
// (forward from the previous keyframe, backward from the next) disagrees with it. A keyframe reached by one
// track only (the first or the last, say) is not flagged when that track started at a keyframe that both of its
// own arrivals condemn: the track carried its start's error, this keyframe is fine.
void DetectKeyframeMismatches(const std::vector<const PoseSample*>& samples, const AnomalyOptions& o,
                              FlagCollector& flags) {
  struct Verdict {
    const PoseSample* sample;
    int arrivals = 0;
    double severity = std::numeric_limits<double>::infinity();  // of the least disagreeing arrival
    double mm = 0;
    bool from_previous = false;  // the only arrival (when arrivals == 1) is the forward one
  };
  std::vector<Verdict> keys;
  for (const PoseSample* s : samples) {
    if (!s->is_keyframe) continue;
    Verdict v{s};
    auto judge = [&](const std::optional<Eigen::Matrix3d>& R, const std::optional<Eigen::Vector3d>& t, bool fwd) {
      if (!R || !t) return;
      ++v.arrivals;
      v.from_previous = fwd;
      const double dt = (*t - s->t).norm();
      const double sev = std::max(dt / o.keyframe_mismatch_mm, AngleDeg(*R, s->R) / o.keyframe_mismatch_deg);
      if (sev < v.severity) {
        v.severity = sev;
        v.mm = dt;
      }
    };
    judge(s->forward_R, s->forward_t, true);
    judge(s->backward_R, s->backward_t, false);
    keys.push_back(v);
  }
  auto condemned = [&](size_t i) { return keys[i].arrivals == 2 && keys[i].severity > 1.0; };
  for (size_t i = 0; i < keys.size(); ++i) {
    const Verdict& v = keys[i];
    if (v.arrivals == 0 || !(v.severity > 1.0)) continue;
    if (v.arrivals == 1) {
      const bool source_known = v.from_previous ? i > 0 : i + 1 < keys.size();
      const size_t source = v.from_previous ? i - 1 : i + 1;
      if (source_known && condemned(source)) continue;
    }
    flags.Add(AnomalyType::kKeyframeMismatch, v.sample->frame, v.sample->frame, v.severity, v.mm);
  }
}

}  // namespace

const char* AnomalyTypeName(AnomalyType type) {
  for (const auto& n : kTypeNames)
    if (n.type == type) return n.name;
  return "unknown";
}

std::optional<AnomalyType> AnomalyTypeFromName(const std::string& name) {
  for (const auto& n : kTypeNames)
    if (name == n.name) return n.type;
  return std::nullopt;
}

std::string AnomalyTypeLabel(const std::string& name) {
  for (const auto& t : kTypeTexts)
    if (name == t.name) return t.label;
  return name;
}

const char* AnomalyTypeDescription(const std::string& name) {
  for (const auto& t : kTypeTexts)
    if (name == t.name) return t.description;
  return "";
}

std::vector<AnomalyType> AllAnomalyTypes() {
  std::vector<AnomalyType> out;
  for (const auto& n : kTypeNames) out.push_back(n.type);
  return out;
}

bool IsFrameContentAnomaly(AnomalyType type) {
  return type >= AnomalyType::kBlackFrames && type <= AnomalyType::kSceneCut;
}

bool AnomalyOptions::Check() const {
  return robust_k > 0 && translation_floor_mm >= 0 && rotation_floor_deg >= 0 && translation_cap_mm > 0 &&
         rotation_cap_deg > 0 && min_depth_mm < max_depth_mm && image_margin >= 0 && min_inliers >= 0 &&
         max_reprojection_px > 0 && min_visible_fraction >= 0 && disagreement_mm > 0 && disagreement_deg > 0 &&
         keyframe_mismatch_mm > 0 && keyframe_mismatch_deg > 0 && orthonormal_tolerance > 0 && merge_gap_frames >= 0 &&
         content.Check() && overexposed_fraction > 0 && overexposed_fraction <= 1 && overexposed_margin >= 0 &&
         underexposed_ratio > 0 && underexposed_ratio < 1 && blur_sharpness_ratio > 0 && blur_sharpness_ratio < 1 &&
         smoke_contrast_ratio > 0 && smoke_contrast_ratio < 1 && smoke_sharpness_ratio > 0 &&
         smoke_sharpness_ratio < 1 && duplicate_difference >= 0 && scene_cut_k > 0 && scene_cut_min_difference > 0 &&
         interpolated_span_s >= 0 && low_confidence >= 0 && low_confidence <= 1 && low_confidence_frames >= 1 &&
         (!box_min || (box_max && (box_min->array() <= box_max->array()).all()));
}

std::vector<AnomalyFlag> DetectAnomalies(std::vector<PoseSample> samples, const Eigen::Vector3d& twin_centroid,
                                         const CameraModel& camera, const AnomalyOptions& options) {
  if (!options.Check()) throw std::invalid_argument("AnomalyOptions: inconsistent thresholds");
  std::stable_sort(samples.begin(), samples.end(),
                   [](const PoseSample& a, const PoseSample& b) { return a.frame < b.frame; });
  FlagCollector flags;
  std::vector<const PoseSample*> valid;
  for (const PoseSample& s : samples) {
    if (IsDegenerate(s, options.orthonormal_tolerance)) {
      flags.Add(AnomalyType::kDegenerate, s.frame, s.frame, kHardSeverity, std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    valid.push_back(&s);
    DetectWorkspace(s, twin_centroid, camera, options, flags);
    DetectWeak(s, options, flags);
    DetectDisagreement(s, options, flags);
  }
  DetectKeyframeMismatches(valid, options, flags);
  DetectAbrupt(valid, options, flags);
  // Gaps: frames without a pose between two tracked (or keyframe-and-tracked) neighbours.
  for (size_t i = 1; i < samples.size(); ++i) {
    const PoseSample& a = samples[i - 1];
    const PoseSample& b = samples[i];
    const int64_t missing = b.frame - a.frame - 1;
    const bool inside_track = (a.is_tracked || a.is_keyframe) && (b.is_tracked || b.is_keyframe) &&
                              (a.is_tracked || b.is_tracked);
    if (missing > 0 && inside_track)
      flags.Add(AnomalyType::kGap, a.frame + 1, b.frame - 1, 1.0 + static_cast<double>(missing),
                static_cast<double>(missing));
  }
  // NaN values in JSON output are not portable: degenerate flags report value 0.
  std::vector<AnomalyFlag> out = flags.Merge(options.merge_gap_frames);
  for (AnomalyFlag& f : out)
    if (!std::isfinite(f.value)) f.value = 0.0;
  return out;
}

}  // namespace twinlabel
