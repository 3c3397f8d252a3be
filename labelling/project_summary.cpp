#include "labelling/project_summary.h"

#include "labelling/record_json.h"

namespace twinlabel {

StatusOr<nlohmann::json> DescribeProjectJson(const ProjectStore& store) {
  StatusOr<std::vector<SequenceSummary>> summaries = store.Summarise();
  if (!summaries.ok()) return summaries.status();
  StatusOr<std::vector<TwinRecord>> twins = store.ListTwins();
  if (!twins.ok()) return twins.status();
  StatusOr<std::map<std::string, std::string>> settings = store.Settings();
  if (!settings.ok()) return settings.status();
  nlohmann::json doc;
  doc["kind"] = "project";
  doc["schema_version"] = ProjectStore::SchemaVersion();
  doc["author"] = store.author();
  doc["created_at"] = settings->count("created_at") ? settings->at("created_at") : "";
  doc["read_only"] = store.read_only();
  nlohmann::json twin_list = nlohmann::json::array();
  for (const TwinRecord& t : *twins) twin_list.push_back(TwinToJson(t));
  doc["twins"] = twin_list;
  nlohmann::json sequences = nlohmann::json::array();
  int64_t keyframes = 0, tracked = 0, anomalies = 0, open = 0;
  for (const SequenceSummary& s : *summaries) {
    nlohmann::json j = SequenceToJson(s.sequence);
    StatusOr<std::vector<KeyframeRecord>> keys = store.ListKeyframes(s.sequence.id);
    if (!keys.ok()) return keys.status();
    nlohmann::json frames = nlohmann::json::array();
    for (const KeyframeRecord& k : *keys) frames.push_back(k.frame);
    j["keyframes"] = s.num_keyframes;
    j["keyframe_frames"] = frames;
    j["tracked_frames"] = s.num_posed_frames;
    nlohmann::json by_source = nlohmann::json::object();
    for (int i = 0; i < kNumPoseSources; ++i)
      if (s.posed_frames_by_source[i] > 0)
        by_source[PoseSourceName(static_cast<PoseSource>(i))] = s.posed_frames_by_source[i];
    j["poses_by_source"] = by_source;
    j["anomalies"] = s.num_anomalies;
    j["open_anomalies"] = s.num_open_anomalies;
    sequences.push_back(j);
    keyframes += s.num_keyframes;
    tracked += s.num_posed_frames;
    anomalies += s.num_anomalies;
    open += s.num_open_anomalies;
  }
  doc["sequences"] = sequences;
  doc["totals"] = {{"sequences", summaries->size()},
                   {"keyframes", keyframes},
                   {"tracked_frames", tracked},
                   {"anomalies", anomalies},
                   {"open_anomalies", open}};
  return doc;
}

}  // namespace twinlabel
