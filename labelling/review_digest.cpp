#include "labelling/review_digest.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace twinlabel {
namespace {

constexpr double kRotationQuantum = 1e-9;     // rotation matrix entries (~rad for small rotations)
constexpr double kTranslationQuantum = 1e-6;  // mm

int64_t Quantise(double value, double quantum) {
  if (!std::isfinite(value)) return INT64_MIN;  // the store refuses such poses; a fixed value all the same
  return static_cast<int64_t>(std::llround(value / quantum));
}

// 64-bit FNV-1a over the bytes of `v`, continuing from `h`.
uint64_t Mix(uint64_t h, uint64_t v) {
  for (int i = 0; i < 8; ++i) {
    h ^= (v >> (8 * i)) & 0xffu;
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace

PoseDigester::PoseDigester(const std::vector<KeyframeRecord>& keyframes, const std::vector<FramePose>& poses) {
  auto add = [&](int64_t frame, int kind, PoseSource source, const Rigid3& pose) {
    Row r;
    r.frame = frame;
    r.kind = kind;
    r.source = static_cast<int>(source);
    const Eigen::Matrix3d R = pose.RotationMatrix();
    for (int i = 0; i < 9; ++i) r.values[i] = Quantise(R(i / 3, i % 3), kRotationQuantum);
    for (int i = 0; i < 3; ++i) r.values[9 + i] = Quantise(pose.translation[i], kTranslationQuantum);
    rows_.push_back(r);
  };
  rows_.reserve(keyframes.size() + poses.size());
  for (const KeyframeRecord& k : keyframes) add(k.frame, 0, k.source, k.cam_from_twin);
  for (const FramePose& p : poses) add(p.frame, 1, p.source, p.cam_from_twin);
  // Full order (a duplicate frame of one kind cannot come from the store, but must not make the digest depend on
  // the input order either).
  std::sort(rows_.begin(), rows_.end(), [](const Row& a, const Row& b) {
    if (a.frame != b.frame) return a.frame < b.frame;
    if (a.kind != b.kind) return a.kind < b.kind;
    if (a.source != b.source) return a.source < b.source;
    return std::lexicographical_compare(std::begin(a.values), std::end(a.values), std::begin(b.values),
                                        std::end(b.values));
  });
}

std::string PoseDigester::Digest(int64_t first, int64_t last) const {
  // Two FNV-1a streams with different offsets: 128 bits, so that an accidental match is out of the question.
  uint64_t h1 = 0xcbf29ce484222325ull, h2 = 0x84222325cbf29ce4ull;
  auto mix = [&](uint64_t v) {
    h1 = Mix(h1, v);
    h2 = Mix(h2, v ^ 0x9e3779b97f4a7c15ull);
  };
  auto it = std::lower_bound(rows_.begin(), rows_.end(), first,
                             [](const Row& r, int64_t frame) { return r.frame < frame; });
  uint64_t count = 0;
  for (; it != rows_.end() && it->frame <= last; ++it, ++count) {
    mix(static_cast<uint64_t>(it->frame));
    mix(static_cast<uint64_t>(it->kind * 256 + it->source));
    for (int64_t v : it->values) mix(static_cast<uint64_t>(v));
  }
  mix(count);
  char text[40];
  std::snprintf(text, sizeof(text), "pd1:%016llx%016llx", static_cast<unsigned long long>(h1),
                static_cast<unsigned long long>(h2));
  return text;
}

std::string PoseDigest(const std::vector<KeyframeRecord>& keyframes, const std::vector<FramePose>& poses,
                       int64_t first, int64_t last) {
  return PoseDigester(keyframes, poses).Digest(first, last);
}

}  // namespace twinlabel
