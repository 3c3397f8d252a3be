#include "labelling/project_types.h"

#include <array>

namespace twinlabel {
namespace {

constexpr std::array<const char*, kNumPoseSources> kSourceNames = {
    "manual", "tracked_forward", "tracked_backward", "fused", "interpolated",
    "registered_icp", "registered_learned", "imported"};
constexpr std::array<const char*, 6> kPhaseNames = {
    "", "kidney_exposure", "vascular_dissection", "tumour_identification", "tumour_resection", "reconstruction"};
constexpr std::array<const char*, 4> kReviewNames = {"open", "accepted", "fixed", "excluded"};

template <typename Enum, size_t N>
std::optional<Enum> FromName(const std::array<const char*, N>& names, const std::string& name) {
  for (size_t i = 0; i < N; ++i)
    if (name == names[i]) return static_cast<Enum>(i);
  return std::nullopt;
}

}  // namespace

const char* PoseSourceName(PoseSource source) {
  const int i = static_cast<int>(source);
  return i >= 0 && i < kNumPoseSources ? kSourceNames[i] : "unknown";
}

std::optional<PoseSource> PoseSourceFromName(const std::string& name) {
  return FromName<PoseSource>(kSourceNames, name);
}

const char* SurgicalPhaseName(SurgicalPhase phase) {
  const size_t i = static_cast<size_t>(phase);
  return i < kPhaseNames.size() ? kPhaseNames[i] : "";
}

std::optional<SurgicalPhase> SurgicalPhaseFromName(const std::string& name) {
  if (name == "none") return SurgicalPhase::kNone;
  return FromName<SurgicalPhase>(kPhaseNames, name);
}

const char* ReviewStateName(ReviewState state) {
  const size_t i = static_cast<size_t>(state);
  return i < kReviewNames.size() ? kReviewNames[i] : "open";
}

std::optional<ReviewState> ReviewStateFromName(const std::string& name) {
  return FromName<ReviewState>(kReviewNames, name);
}

}  // namespace twinlabel
