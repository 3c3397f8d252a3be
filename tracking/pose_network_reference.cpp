#include "tracking/pose_network_reference.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace twinlabel {

StatusOr<ReferenceComparison> CompareWithReferenceOutputs(PoseNetwork& network, const std::string& reference_json) {
  std::ifstream in(reference_json);
  if (!in) return Status::Error("cannot open reference outputs " + reference_json);
  const std::filesystem::path folder = std::filesystem::path(reference_json).parent_path();
  ReferenceComparison result;
  try {
    const nlohmann::json doc = nlohmann::json::parse(in);
    result.tolerance = doc.value("tolerance", 1e-4);
    for (const auto& r : doc.at("references")) {
      const std::string image_path = (folder / r.at("image").get<std::string>()).string();
      const cv::Mat image = cv::imread(image_path, cv::IMREAD_COLOR);
      if (image.empty()) return Status::Error("cannot read reference image " + image_path);
      auto blob = network.MakeInput(image);
      if (!blob.ok()) return blob.status().WithContext(image_path);
      auto out = network.Run(*blob);
      if (!out.ok()) return out.status().WithContext(image_path);
      const auto& expected = r.at("output");
      if (expected.size() != out->size())
        return Status::Error(reference_json + ": " + std::to_string(expected.size()) + " reference values but the " +
                             "network gives " + std::to_string(out->size()));
      for (size_t i = 0; i < out->size(); ++i)
        result.max_abs_diff = std::max(result.max_abs_diff, std::abs((*out)[i] - expected[i].get<double>()));
      ++result.references;
    }
  } catch (const std::exception& e) {
    return Status::Error("reference outputs " + reference_json + ": " + e.what());
  }
  if (result.references == 0) return Status::Error("reference outputs " + reference_json + " list no images");
  return result;
}

}  // namespace twinlabel
