#include "labelling/keyframe_timing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace twinlabel {
namespace {

KeyframeTimeStats Stats(std::vector<double> seconds) {
  KeyframeTimeStats s;
  s.count = static_cast<int>(seconds.size());
  if (seconds.empty()) return s;
  std::sort(seconds.begin(), seconds.end());
  auto at = [&](double q) {  // linear interpolation between order statistics
    const double pos = q * static_cast<double>(seconds.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos)), hi = std::min(lo + 1, seconds.size() - 1);
    return seconds[lo] + (pos - static_cast<double>(lo)) * (seconds[hi] - seconds[lo]);
  };
  s.median_s = at(0.5);
  s.p90_s = at(0.9);
  return s;
}

nlohmann::json StatsJson(const std::map<std::string, KeyframeTimeStats>& by_author) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [author, s] : by_author) j[author] = {{"count", s.count}, {"median_s", s.median_s}, {"p90_s", s.p90_s}};
  return j;
}

}  // namespace

std::string FrameTarget(int64_t sequence_id, int64_t frame) {
  return "sequence " + std::to_string(sequence_id) + " frame " + std::to_string(frame);
}

double ParseAuditTime(const std::string& iso) {
  int year, month, day, hour, minute;
  double second;
  if (std::sscanf(iso.c_str(), "%d-%d-%dT%d:%d:%lf", &year, &month, &day, &hour, &minute, &second) != 6)
    return std::nan("");
  std::tm t{};
  t.tm_year = year - 1900;
  t.tm_mon = month - 1;
  t.tm_mday = day;
  t.tm_hour = hour;
  t.tm_min = minute;
  t.tm_sec = 0;
  return static_cast<double>(timegm(&t)) + second;
}

KeyframeTiming ComputeKeyframeTiming(const std::vector<AuditEntry>& entries) {
  // (author, target) -> time of the latest opening not yet used, and whether it was a proposal.
  struct Open {
    double time;
    bool proposal;
  };
  std::map<std::pair<std::string, std::string>, Open> open;
  struct Sample {
    std::string author, target;
    bool proposal;
    double seconds;
    bool undone = false;
  };
  std::vector<Sample> samples;
  for (const AuditEntry& e : entries) {
    const double t = ParseAuditTime(e.time);
    if (!std::isfinite(t)) continue;
    const auto key = std::make_pair(e.author, e.target);
    if (e.action == kOpenFrameAction || e.action == kOpenProposalAction) {
      open[key] = {t, e.action == kOpenProposalAction};
      continue;
    }
    if (e.action == "undo:set_keyframe" || e.action == "undo:accept_proposal") {
      // An undone write is no keyframe: its sample goes (the latest live one of that author and frame).
      for (auto it = samples.rbegin(); it != samples.rend(); ++it)
        if (!it->undone && it->author == e.author && it->target == e.target) {
          it->undone = true;
          break;
        }
      continue;
    }
    const bool accept = e.action == "accept_proposal";
    if (!accept && e.action != "set_keyframe") continue;
    auto it = open.find(key);
    if (it == open.end() || it->second.proposal != accept) continue;
    samples.push_back({e.author, e.target, accept, std::max(0.0, t - it->second.time)});
    open.erase(it);
  }
  std::map<std::string, std::vector<double>> manual, proposed;
  for (const Sample& s : samples)
    if (!s.undone) (s.proposal ? proposed : manual)[s.author].push_back(s.seconds);
  KeyframeTiming out;
  for (auto& [author, s] : manual) out.manual[author] = Stats(s);
  for (auto& [author, s] : proposed) out.proposed[author] = Stats(s);
  return out;
}

nlohmann::json KeyframeTimingJson(const KeyframeTiming& timing) {
  return {{"manual", StatsJson(timing.manual)}, {"proposed", StatsJson(timing.proposed)}};
}

}  // namespace twinlabel
