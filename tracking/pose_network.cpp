#include "tracking/pose_network.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/dnn.hpp>

namespace twinlabel {
namespace {

using nlohmann::json;

template <size_t N>
std::array<double, N> ReadArray(const json& j, const char* key) {
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).size() != N)
    throw std::runtime_error(std::string("\"") + key + "\" must be an array of " + std::to_string(N) + " numbers");
  std::array<double, N> out{};
  for (size_t i = 0; i < N; ++i) out[i] = j.at(key).at(i).get<double>();
  return out;
}

Eigen::Matrix3d ReadMatrix3(const json& k) {
  std::vector<double> flat;
  if (k.is_array() && k.size() == 3 && k[0].is_array()) {
    for (const auto& row : k) {
      if (!row.is_array() || row.size() != 3) throw std::runtime_error("\"K_default\" rows must hold 3 numbers");
      for (const auto& x : row) flat.push_back(x.get<double>());
    }
  } else if (k.is_array() && k.size() == 9) {
    for (const auto& x : k) flat.push_back(x.get<double>());
  } else {
    throw std::runtime_error("\"K_default\" must be 3 rows of 3 numbers or 9 numbers (row-major)");
  }
  Eigen::Matrix3d K;
  for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = flat[static_cast<size_t>(i)];
  return K;
}

Rigid3 ReadPose(const json& j) {
  const auto r = ReadArray<9>(j, "R");
  const auto t = ReadArray<3>(j, "t");
  Eigen::Matrix3d R;
  for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = r[static_cast<size_t>(i)];
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return Rigid3(svd.matrixU() * svd.matrixV().transpose(), Eigen::Vector3d(t[0], t[1], t[2]));
}

PoseNetworkCard ParseCard(const json& j) {
  if (j.value("format", std::string()) != "twinlabel-pose-network-1")
    throw std::runtime_error("\"format\" must be \"twinlabel-pose-network-1\"");
  PoseNetworkCard card;
  card.version = j.value("version", std::string());
  const json& in = j.at("input");
  card.input_size = in.at("size").get<int>();
  if (card.input_size <= 0 || card.input_size > 4096) throw std::runtime_error("\"input.size\" must be 1..4096");
  const std::string order = in.value("colour_order", std::string("rgb"));
  if (order != "rgb" && order != "bgr") throw std::runtime_error("\"input.colour_order\" must be \"rgb\" or \"bgr\"");
  card.rgb = order == "rgb";
  card.scale = in.value("scale", 1.0 / 255.0);
  card.mean = ReadArray<3>(in, "mean");
  card.std = ReadArray<3>(in, "std");
  for (double s : card.std)
    if (!(s > 0)) throw std::runtime_error("\"input.std\" values must be positive");
  card.K_default = ReadMatrix3(j.at("K_default"));
  if (!(card.K_default(0, 0) > 0 && card.K_default(1, 1) > 0))
    throw std::runtime_error("\"K_default\" needs positive focal lengths");
  const json& out = j.at("output");
  const std::string layout = out.at("layout").get<std::string>();
  if (layout == "r9t3") card.layout = PoseOutputLayout::kRotation9;
  else if (layout == "r6t3") card.layout = PoseOutputLayout::kRotation6;
  else throw std::runtime_error("\"output.layout\" must be \"r9t3\" (R row-major + t) or \"r6t3\" (6D rotation + t)");
  const std::string frame = j.at("pose_frame").get<std::string>();
  if (frame == "prototype") card.frame = PoseNetworkFrame::kPrototype;
  else if (frame == "twin") card.frame = PoseNetworkFrame::kTwin;
  else throw std::runtime_error("\"pose_frame\" must be \"prototype\" or \"twin\"");
  card.refinement_in_graph = j.value("iterative_refinement_in_graph", false);
  if (j.contains("mean_pose")) card.mean_pose = ReadPose(j.at("mean_pose"));
  if (j.contains("training")) card.training_summary = j.at("training").dump();
  if (j.contains("training_distribution")) {
    const json& d = j.at("training_distribution");
    const json& o = d.at("outputs");
    PoseTrainingDistribution dist;
    dist.min = ReadArray<12>(o, "min");
    dist.max = ReadArray<12>(o, "max");
    dist.mean = ReadArray<12>(o, "mean");
    dist.std = ReadArray<12>(o, "std");
    dist.count = o.value("count", int64_t{0});
    for (size_t i = 0; i < 12; ++i)
      if (!(dist.min[i] <= dist.max[i]))
        throw std::runtime_error("\"training_distribution.outputs\": min must not exceed max");
    if (d.contains("rotation")) {
      const auto r = ReadArray<9>(d.at("rotation"), "mean_R");
      Eigen::Matrix3d R;
      for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = r[static_cast<size_t>(i)];
      if (!R.allFinite() || !R.isUnitary(1e-6) || R.determinant() <= 0)
        throw std::runtime_error("\"training_distribution.rotation.mean_R\" must be a rotation matrix");
      dist.mean_rotation = R;
      dist.max_angle_from_mean = d.at("rotation").at("max_angle_deg").get<double>() * M_PI / 180.0;
    }
    if (d.contains("image")) {
      const json& im = d.at("image");
      if (im.value("colour_order", std::string("rgb")) != "rgb")
        throw std::runtime_error("\"training_distribution.image.colour_order\" must be \"rgb\"");
      dist.image_mean_rgb = ReadArray<3>(im, "channel_mean");
      dist.image_mean_std_rgb = ReadArray<3>(im, "channel_mean_std");
    }
    card.distribution = dist;
  }
  return card;
}

}  // namespace

std::string DefaultCardPath(const std::string& model_path) {
  std::filesystem::path p(model_path);
  if (p.extension() == ".onnx") p.replace_extension("");
  return p.string() + ".card.json";
}

StatusOr<PoseNetworkCard> ReadPoseNetworkCard(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot open model card " + path + " (expected beside the model as <name>.card.json)");
  try {
    return ParseCard(json::parse(in));
  } catch (const std::exception& e) {
    return Status::Error("model card " + path + ": " + e.what());
  }
}

StatusOr<Rigid3> PoseFromNetworkOutput(const std::vector<float>& output, PoseOutputLayout layout,
                                       double* orthonormality_error) {
  const size_t expected = layout == PoseOutputLayout::kRotation9 ? 12 : 9;
  if (output.size() != expected)
    return Status::Error("the network gave " + std::to_string(output.size()) + " values, its card's layout needs " +
                         std::to_string(expected));
  for (float v : output)
    if (!std::isfinite(v)) return Status::Error("the network gave a non-finite value (NaN or inf)");
  Eigen::Matrix3d raw, R;
  if (layout == PoseOutputLayout::kRotation9) {
    for (int i = 0; i < 9; ++i) raw(i / 3, i % 3) = output[static_cast<size_t>(i)];
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(raw, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (svd.singularValues()(1) < 1e-6 * std::max(1.0, svd.singularValues()(0)))
      return Status::Error("the network's rotation is degenerate (rank < 2)");
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    R = svd.matrixU() * D * svd.matrixV().transpose();
  } else {
    const Eigen::Vector3d a1(output[0], output[1], output[2]), a2(output[3], output[4], output[5]);
    const Eigen::Vector3d b1 = a1.normalized();
    const Eigen::Vector3d u2 = a2 - b1.dot(a2) * b1;
    if (a1.norm() < 1e-9 || u2.norm() < 1e-9) return Status::Error("the network's 6D rotation is degenerate");
    const Eigen::Vector3d b2 = u2.normalized();
    R.col(0) = b1;
    R.col(1) = b2;
    R.col(2) = b1.cross(b2);
    raw = R;
    raw.col(0) = a1;
    raw.col(1) = a2;
  }
  if (orthonormality_error) *orthonormality_error = (raw - R).norm();
  const size_t k = expected - 3;
  return Rigid3(R, Eigen::Vector3d(output[k], output[k + 1], output[k + 2]));
}

struct PoseNetwork::Impl {
  cv::dnn::Net net;
};

PoseNetwork::PoseNetwork() : impl_(std::make_unique<Impl>()) {}
PoseNetwork::PoseNetwork(PoseNetwork&&) noexcept = default;
PoseNetwork& PoseNetwork::operator=(PoseNetwork&&) noexcept = default;
PoseNetwork::~PoseNetwork() = default;

StatusOr<PoseNetwork> PoseNetwork::Load(const std::string& model_path, const std::string& card_path) {
  if (!std::filesystem::is_regular_file(model_path)) return Status::Error("model " + model_path + " does not exist");
  auto card = ReadPoseNetworkCard(card_path.empty() ? DefaultCardPath(model_path) : card_path);
  if (!card.ok()) return card.status();
  PoseNetwork network;
  network.card_ = *card;
  try {
    network.impl_->net = cv::dnn::readNetFromONNX(model_path);
  } catch (const cv::Exception& e) {
    return Status::Error("model " + model_path + " is not an ONNX model OpenCV can read: " + e.what());
  }
  if (network.impl_->net.empty()) return Status::Error("model " + model_path + " has no layers");
  network.impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  network.impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // One run on a mid-grey input checks the input size and the output count against the card.
  const int s = card->input_size;
  auto probe = network.MakeInput(cv::Mat(s, s, CV_8UC3, cv::Scalar::all(128)));
  if (!probe.ok()) return probe.status();
  auto out = network.Run(*probe);
  if (!out.ok())
    return out.status().WithContext("model " + model_path + " on a " + std::to_string(s) + "x" + std::to_string(s) +
                                    " input (the card's input.size)");
  if (static_cast<int>(out->size()) != card->OutputCount())
    return Status::Error("model " + model_path + " gives " + std::to_string(out->size()) +
                         " values but its card's output layout needs " + std::to_string(card->OutputCount()));
  return network;
}

StatusOr<FrameStandardiser> PoseNetwork::MakeStandardiser(const CameraModel& real) const {
  StandardisationOptions options;
  options.K_default = card_.K_default;
  options.size = card_.input_size;
  return FrameStandardiser::Create(real, options);
}

StatusOr<cv::Mat> PoseNetwork::MakeInput(const cv::Mat& image) const {
  const int s = card_.input_size;
  if (image.type() != CV_8UC3)
    return Status::Error("the network input must be an 8-bit 3-channel image (BGR)");
  if (image.cols != s || image.rows != s)
    return Status::Error("the network takes " + std::to_string(s) + "x" + std::to_string(s) + " images, got " +
                         std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                         " (standardise frames with MakeStandardiser)");
  const int dims[4] = {1, 3, s, s};
  cv::Mat blob(4, dims, CV_32F);
  float* planes[3];
  for (int c = 0; c < 3; ++c) planes[c] = blob.ptr<float>(0, c);
  // Per channel and byte value: (v / (1 / scale) - mean) / std in float32, the same IEEE operations as the
  // training script's (u8.float() / 255 - mean) / std, so the blob is bit-identical to PyTorch's.
  float lut[3][256];
  const float divisor = static_cast<float>(1.0 / card_.scale);
  for (int c = 0; c < 3; ++c)
    for (int b = 0; b < 256; ++b)
      lut[c][b] = (static_cast<float>(b) / divisor - static_cast<float>(card_.mean[c])) /
                  static_cast<float>(card_.std[c]);
  for (int v = 0; v < s; ++v) {
    const uint8_t* row = image.ptr<uint8_t>(v);
    for (int u = 0; u < s; ++u) {
      const uint8_t* px = row + 3 * u;  // B, G, R
      for (int c = 0; c < 3; ++c) {
        planes[c][v * s + u] = lut[c][px[card_.rgb ? 2 - c : c]];
      }
    }
  }
  return blob;
}

StatusOr<std::vector<float>> PoseNetwork::Run(const cv::Mat& blob) {
  cv::Mat out;
  try {
    impl_->net.setInput(blob);
    out = impl_->net.forward();
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("the network failed to run: ") + e.what());
  }
  if (out.depth() != CV_32F) return Status::Error("the network's output is not float32");
  std::vector<float> values(out.ptr<float>(), out.ptr<float>() + out.total());
  for (float v : values)
    if (!std::isfinite(v)) return Status::Error("the network gave a non-finite value (NaN or inf)");
  return values;
}

StatusOr<PoseNetworkPrediction> PoseNetwork::Predict(const cv::Mat& standardised_bgr,
                                                     const std::optional<Rigid3>& prototype_from_twin) {
  auto blob = MakeInput(standardised_bgr);
  if (!blob.ok()) return blob.status();
  auto raw = Run(*blob);
  if (!raw.ok()) return raw.status();
  PoseNetworkPrediction p;
  const cv::Scalar bgr = cv::mean(standardised_bgr);
  p.image_mean_rgb = {bgr[2], bgr[1], bgr[0]};
  auto pose = PoseFromNetworkOutput(*raw, card_.layout, &p.orthonormality_error);
  if (!pose.ok()) return pose.status();
  p.raw = std::move(*raw);
  p.network_pose = *pose;
  p.cam_from_twin = card_.frame == PoseNetworkFrame::kPrototype
                        ? *pose * prototype_from_twin.value_or(Rigid3::Identity())
                        : *pose;
  return p;
}

StatusOr<PoseNetworkPrediction> PoseNetwork::PredictFrame(const FrameStandardiser& standardiser,
                                                          const cv::Mat& frame_bgr,
                                                          const std::optional<Rigid3>& prototype_from_twin) {
  auto image = standardiser.Apply(frame_bgr);
  if (!image.ok()) return image.status();
  return Predict(*image, prototype_from_twin);
}

}  // namespace twinlabel
