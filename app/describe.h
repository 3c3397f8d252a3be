#pragma once
// Descriptions printed by `twinlabel info`, one function per kind of file (each in describe_<kind>.cpp).
#include <nlohmann/json.hpp>
#include <string>

#include "core/status.h"

namespace twinlabel::app {

StatusOr<nlohmann::json> DescribeProject(const std::string& path);
StatusOr<nlohmann::json> DescribeVideo(const std::string& path);
StatusOr<nlohmann::json> DescribeMeshOrTwin(const std::string& path);
StatusOr<nlohmann::json> DescribeCalibration(const std::string& path);

}  // namespace twinlabel::app
