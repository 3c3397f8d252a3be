#pragma once
// Learned registration: an image -> pose network (ONNX, run on the CPU with OpenCV DNN) and its model card, the
// JSON file beside it that says how the network was trained: input size, colour order, normalisation, K_default,
// output layout and the frame its pose is in. Pre-processing is the regression export's FrameStandardiser, so the
// network sees exactly the pixels it was trained on.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "assets/image_standardisation.h"
#include "core/camera_model.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel {

// How the network's output vector holds the pose (t always last, in mm, OpenCV camera of K_default).
enum class PoseOutputLayout {
  kRotation9 = 0,  // 12 values: R row-major (orthonormalised by SVD here), then t
  kRotation6 = 1,  // 9 values: the first two columns of R (r00 r10 r20, r01 r11 r21; Gram-Schmidt here), then t
};

// The frame of the pose the network predicts: cam_from_prototype (the regression export's label) or cam_from_twin.
enum class PoseNetworkFrame { kPrototype = 0, kTwin = 1 };

// What the training data looked like (card key "training_distribution"), for the out-of-range check of
// tracking/pose_network_range.h: per pose value (R row-major then t mm, in the card's frame) the training labels'
// range, mean and std, the spread of the rotations, and per colour channel (RGB, 0-255) the mean and std of the
// training images' own means.
struct PoseTrainingDistribution {
  std::array<double, 12> min{}, max{}, mean{}, std{};
  int64_t count = 0;  // training labels
  // The labels' mean rotation and the largest geodesic angle (rad) of a label from it; absent in older cards.
  std::optional<Eigen::Matrix3d> mean_rotation;
  double max_angle_from_mean = 0;
  std::optional<std::array<double, 3>> image_mean_rgb, image_mean_std_rgb;
};

// The model card (JSON, format "twinlabel-pose-network-1"); see tools/train/README.md for the file.
struct PoseNetworkCard {
  std::string version;
  int input_size = 0;                       // the network takes 1 x 3 x S x S
  bool rgb = true;                          // channel order of the network input (the export's images are BGR)
  double scale = 1.0 / 255.0;               // pixel value -> [0, 1] before mean/std
  std::array<double, 3> mean = {0, 0, 0};   // per input channel, after scaling
  std::array<double, 3> std = {1, 1, 1};
  Eigen::Matrix3d K_default = Eigen::Matrix3d::Identity();  // intrinsics of the S x S input
  PoseOutputLayout layout = PoseOutputLayout::kRotation9;
  PoseNetworkFrame frame = PoseNetworkFrame::kPrototype;
  bool refinement_in_graph = false;         // iterative error feedback is part of the exported graph
  std::optional<Rigid3> mean_pose;          // mean training label (in `frame`), the no-information baseline
  std::optional<PoseTrainingDistribution> distribution;  // absent in cards of older trainers
  std::string training_summary;             // free text (data, epochs, figures), shown by `register learned`
  int OutputCount() const { return layout == PoseOutputLayout::kRotation9 ? 12 : 9; }
};

// Reads a model card; the message names the file and the key when something is missing or malformed.
StatusOr<PoseNetworkCard> ReadPoseNetworkCard(const std::string& path);
// The card path used when none is given: "<model without .onnx>.card.json".
std::string DefaultCardPath(const std::string& model_path);

// Output vector -> pose: R orthonormalised (SVD for 9 values, Gram-Schmidt for 6), t in mm. Fails on
// non-finite values or a degenerate rotation. `orthonormality_error` (optional) gets |R_raw - R|_F.
StatusOr<Rigid3> PoseFromNetworkOutput(const std::vector<float>& output, PoseOutputLayout layout,
                                       double* orthonormality_error = nullptr);

// One prediction: the network's own pose (in card.frame), cam_from_twin, and the raw output values.
struct PoseNetworkPrediction {
  Rigid3 network_pose;            // cam_from_prototype or cam_from_twin, as the card says
  Rigid3 cam_from_twin;
  std::vector<float> raw;         // output values as the network gave them
  double orthonormality_error = 0;  // Frobenius distance of the raw rotation to the orthonormalised one
  std::array<double, 3> image_mean_rgb{};  // mean of the standardised input image per channel (R, G, B; 0-255)
};

class PoseNetwork {
 public:
  // Loads the ONNX model and its card (default: DefaultCardPath(model_path)) and checks by one run on a blank
  // input that the model takes the card's input size and gives the card's number of outputs.
  static StatusOr<PoseNetwork> Load(const std::string& model_path, const std::string& card_path = "");
  PoseNetwork(PoseNetwork&&) noexcept;
  PoseNetwork& operator=(PoseNetwork&&) noexcept;
  ~PoseNetwork();

  const PoseNetworkCard& card() const { return card_; }
  // The standardiser for frames of a real camera: K_default and size from the card (the regression export's).
  StatusOr<FrameStandardiser> MakeStandardiser(const CameraModel& real) const;
  // A standardised S x S 8-bit BGR image -> the 1 x 3 x S x S float blob the network takes (colour order, scale,
  // mean and std of the card). Fails on a wrong size or type.
  StatusOr<cv::Mat> MakeInput(const cv::Mat& standardised_bgr) const;
  // Runs the network on a blob from MakeInput; fails on an OpenCV error or non-finite outputs. Not thread-safe.
  StatusOr<std::vector<float>> Run(const cv::Mat& blob);
  // MakeInput + Run + PoseFromNetworkOutput; cam_from_twin = network_pose * prototype_from_twin for a prototype
  // network (identity when the twin has no prototype_from_twin, as in the export's labels).
  StatusOr<PoseNetworkPrediction> Predict(const cv::Mat& standardised_bgr,
                                          const std::optional<Rigid3>& prototype_from_twin);
  // A real camera's frame: standardise with `standardiser` (from MakeStandardiser), then Predict.
  StatusOr<PoseNetworkPrediction> PredictFrame(const FrameStandardiser& standardiser, const cv::Mat& frame_bgr,
                                               const std::optional<Rigid3>& prototype_from_twin);

 private:
  PoseNetwork();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PoseNetworkCard card_;
};

}  // namespace twinlabel
