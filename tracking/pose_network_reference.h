#pragma once
// The check that an exported ONNX model runs in OpenCV as it ran in PyTorch: the trainer writes a few exported
// images and PyTorch's outputs for them (reference/reference.json beside the model, tools/train/README.md); this
// runs the loaded network on the same images and reports the largest difference.
#include <string>

#include "tracking/pose_network.h"

namespace twinlabel {

struct ReferenceComparison {
  int references = 0;      // images compared
  double max_abs_diff = 0;  // largest |OpenCV - PyTorch| over every output value
  double tolerance = 1e-4;  // from reference.json ("tolerance"), else 1e-4
  bool ok() const { return references > 0 && max_abs_diff <= tolerance; }
};

// Reads `reference_json` (images relative to its folder), runs `network` on each image (MakeInput + Run) and
// compares with the stored outputs. Fails on a missing or malformed file, an unreadable image or a network error;
// a difference above the tolerance is a result (ok() false), not a failure.
StatusOr<ReferenceComparison> CompareWithReferenceOutputs(PoseNetwork& network, const std::string& reference_json);

}  // namespace twinlabel
