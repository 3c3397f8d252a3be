#pragma once
// The tracking settings that change a result, as text for the signature of a tracking task (labelling/track_job):
// a stored task whose signature differs is tracked again. Every field of PropagationOptions and of the option
// structs inside it is listed by name; the few that cannot change a result are listed too, as excluded, so that a
// new field shows up in the digest test (tests/labelling/track_settings_digest_test.cpp) until it is placed.
#include <string>
#include <utility>
#include <vector>

#include "tracking/pose_propagation.h"

namespace twinlabel {

// (name, value) of every option that changes a tracking result, e.g. ("tracker.klt_window_px", "21"); doubles
// are written with 17 significant digits, so any change of value changes the text.
std::vector<std::pair<std::string, std::string>> TrackSettingsFields(const PropagationOptions& options);

// Names of the options left out of the digest because they cannot change a result (memory use; values the
// tracking job replaces by the twin's own).
const std::vector<std::string>& TrackSettingsExcluded();

// "track-settings-v2;" followed by "name=value;" for every field of TrackSettingsFields.
std::string TrackSettingsDigest(const PropagationOptions& options);

}  // namespace twinlabel
