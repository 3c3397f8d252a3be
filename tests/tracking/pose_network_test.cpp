// The learned-registration network (tracking/pose_network.h) with the shipped model of tools/train/model/: OpenCV
// DNN inference equals the PyTorch outputs saved at export, the network input equals the exported image bytes
// after the card's normalisation, held-out synthetic frames beat the mean-pose baseline, and bad files fail with
// a message.
#include "tracking/pose_network.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <unistd.h>

#include "assets/synth_render.h"
#include "assets/synth_scene.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

const std::string kModelDir = std::string(TWINLABEL_SOURCE_DIR) + "/tools/train/model";
const std::string kModel = kModelDir + "/pose_net.onnx";

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A scratch folder for broken copies of the model and card.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("twinlabel_pose_network_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(PoseNetwork, InferenceEqualsPyTorchReferenceOutputs) {
  auto net = PoseNetwork::Load(kModel);
  ASSERT_TRUE(net.ok()) << net.status().message();
  const nlohmann::json ref = ReadJson(kModelDir + "/reference/reference.json");
  ASSERT_GE(ref.at("references").size(), 3u);
  double worst = 0;
  for (const auto& r : ref.at("references")) {
    const cv::Mat image = cv::imread(kModelDir + "/reference/" + r.at("image").get<std::string>(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty());
    auto blob = net->MakeInput(image);
    ASSERT_TRUE(blob.ok()) << blob.status().message();
    // The input: the exported image's bytes normalised as in training (sum and probed values).
    const float* x = blob->ptr<float>();
    EXPECT_NEAR(cv::sum(*blob)[0], r.at("input_sum").get<double>(), 1e-3);  // bit-identical floats; a one-level byte error moves it by 0.0157
    for (size_t i = 0; i < r.at("input_probe_index").size(); ++i)
      EXPECT_NEAR(x[r.at("input_probe_index")[i].get<size_t>()], r.at("input_probe_value")[i].get<double>(), 1e-6);
    auto out = net->Run(*blob);
    ASSERT_TRUE(out.ok()) << out.status().message();
    ASSERT_EQ(out->size(), r.at("output").size());
    for (size_t i = 0; i < out->size(); ++i)
      worst = std::max(worst, std::abs((*out)[i] - r.at("output")[i].get<double>()));
  }
  std::printf("max |OpenCV - PyTorch| over %zu references: %.3g\n", ref.at("references").size(), worst);
  EXPECT_LE(worst, 1e-4);
}

TEST(PoseNetwork, PreprocessingIsTheRegressionExportsStandardiser) {
  auto net = PoseNetwork::Load(kModel);
  ASSERT_TRUE(net.ok()) << net.status().message();
  SynthSceneOptions o;
  o.num_frames = 2;
  o.width = 192;
  o.height = 160;
  o.seed = 5;
  o.distortion = true;
  const SynthScene scene = MakeSynthScene(o);
  SynthRenderer renderer(scene);
  const cv::Mat frame = renderer.Render(1).bgr;
  auto mine = net->MakeStandardiser(scene.camera);
  ASSERT_TRUE(mine.ok()) << mine.status().message();
  StandardisationOptions export_options;  // what ExportRegression builds from K_default and --size
  export_options.K_default = net->card().K_default;
  export_options.size = net->card().input_size;
  auto theirs = FrameStandardiser::Create(scene.camera, export_options);
  ASSERT_TRUE(theirs.ok());
  const cv::Mat a = *mine->Apply(frame), b = *theirs->Apply(frame);
  ASSERT_EQ(a.size(), cv::Size(net->card().input_size, net->card().input_size));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  // And the blob is those bytes, channel-swapped and normalised by the card.
  auto blob = net->MakeInput(a);
  ASSERT_TRUE(blob.ok());
  const int s = net->card().input_size, u = s / 3, v = s / 2;
  for (int c = 0; c < 3; ++c) {
    const double byte = a.at<cv::Vec3b>(v, u)[net->card().rgb ? 2 - c : c];
    const double expected = (byte * net->card().scale - net->card().mean[c]) / net->card().std[c];
    EXPECT_NEAR(blob->ptr<float>(0, c)[v * s + u], expected, 1e-6);
  }
}

double MeanVertexErrorMm(const TriangleMesh& mesh, const Rigid3& a, const Rigid3& b) {
  double sum = 0;
  for (const auto& p : mesh.positions) sum += (a * p.cast<double>() - b * p.cast<double>()).norm();
  return sum / static_cast<double>(mesh.positions.size());
}

// Mean vertex error of the network over frames of a patient (seed) the model never saw, rendered in memory (no
// H.264 round trip, unlike training), divided by that of always predicting the card's mean pose.
double HeldOutRatio(PoseNetwork& net, SynthPreset preset, uint32_t seed) {
  SynthSceneOptions o;
  o.preset = preset;
  o.num_frames = 240;
  o.width = 192;
  o.height = 160;
  o.seed = seed;
  const SynthScene scene = MakeSynthScene(o);
  SynthRenderer renderer(scene);
  auto standardiser = net.MakeStandardiser(scene.camera);
  EXPECT_TRUE(standardiser.ok());
  if (!standardiser.ok()) return 1e9;
  const PatientTwin& twin = scene.kidney.twin;
  const TriangleMesh& mesh = twin.structures.at(std::max(0, twin.FindRole(StructureRole::kParenchyma))).mesh;
  const Rigid3 mean_cam_from_twin = *net.card().mean_pose * twin.prototype_from_twin.value_or(Rigid3::Identity());
  double net_sum = 0, base_sum = 0;
  int n = 0;
  for (int i = 0; i < o.num_frames; i += 12, ++n) {
    auto p = net.PredictFrame(*standardiser, renderer.Render(i).bgr, twin.prototype_from_twin);
    EXPECT_TRUE(p.ok()) << p.status().message();
    if (!p.ok()) return 1e9;
    EXPECT_TRUE(p->cam_from_twin.RotationMatrix().isUnitary(1e-9));
    const Rigid3& gt = scene.frames[static_cast<size_t>(i)].cam_from_twin;
    net_sum += MeanVertexErrorMm(mesh, p->cam_from_twin, gt);
    base_sum += MeanVertexErrorMm(mesh, mean_cam_from_twin, gt);
  }
  std::printf("held-out %s seed %u, %d frames: network %.2f mm, mean pose %.2f mm, ratio %.3f\n", PresetName(preset),
              seed, n, net_sum / n, base_sum / n, net_sum / base_sum);
  return net_sum / base_sum;
}

TEST(PoseNetwork, HeldOutSyntheticPatientsBeatTheMeanPose) {
  auto net = PoseNetwork::Load(kModel);
  ASSERT_TRUE(net.ok()) << net.status().message();
  ASSERT_TRUE(net->card().mean_pose.has_value());
  EXPECT_LE(HeldOutRatio(*net, SynthPreset::kFast, 404), 0.5);
  EXPECT_LE(HeldOutRatio(*net, SynthPreset::kSmooth, 405), 0.5);
  EXPECT_LE(HeldOutRatio(*net, SynthPreset::kOcclusion, 406), 0.5);
}

TEST(PoseNetwork, PrototypeNetworksComposeWithPrototypeFromTwin) {
  auto net = PoseNetwork::Load(kModel);
  ASSERT_TRUE(net.ok()) << net.status().message();
  ASSERT_EQ(net->card().frame, PoseNetworkFrame::kPrototype);
  const int s = net->card().input_size;
  const cv::Mat image(s, s, CV_8UC3, cv::Scalar(40, 90, 160));
  const Rigid3 prototype_from_twin(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized())),
                                   Eigen::Vector3d(5, -3, 12));
  auto p = net->Predict(image, prototype_from_twin);
  ASSERT_TRUE(p.ok()) << p.status().message();
  const Rigid3 expected = p->network_pose * prototype_from_twin;
  EXPECT_LT((p->cam_from_twin.RotationMatrix() - expected.RotationMatrix()).norm(), 1e-12);
  EXPECT_LT((p->cam_from_twin.translation - expected.translation).norm(), 1e-9);
  auto plain = net->Predict(image, std::nullopt);
  ASSERT_TRUE(plain.ok());
  EXPECT_LT((plain->cam_from_twin.translation - plain->network_pose.translation).norm(), 1e-12);
}

TEST(PoseNetworkOutput, OrthonormalisesByTheNearestRotation) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -1, 0.5).normalized()).toRotationMatrix();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<float> out(12);
  for (int i = 0; i < 9; ++i) out[static_cast<size_t>(i)] = static_cast<float>(R(i / 3, i % 3) + noise(rng));
  out[9] = 1.f, out[10] = -2.f, out[11] = 150.f;
  double ortho = 0;
  auto pose = PoseFromNetworkOutput(out, PoseOutputLayout::kRotation9, &ortho);
  ASSERT_TRUE(pose.ok());
  EXPECT_TRUE(pose->RotationMatrix().isUnitary(1e-9));
  EXPECT_NEAR(pose->RotationMatrix().determinant(), 1.0, 1e-9);
  EXPECT_LT((pose->RotationMatrix() - R).norm(), 0.06);
  EXPECT_GT(ortho, 0.0);
  EXPECT_DOUBLE_EQ(pose->translation.z(), 150.0);

  std::vector<float> six = {static_cast<float>(2 * R(0, 0)), static_cast<float>(2 * R(1, 0)),
                            static_cast<float>(2 * R(2, 0)), static_cast<float>(R(0, 1) + 0.1 * R(0, 0)),
                            static_cast<float>(R(1, 1) + 0.1 * R(1, 0)), static_cast<float>(R(2, 1) + 0.1 * R(2, 0)),
                            3.f, 4.f, 5.f};
  auto pose6 = PoseFromNetworkOutput(six, PoseOutputLayout::kRotation6);
  ASSERT_TRUE(pose6.ok());
  EXPECT_LT((pose6->RotationMatrix() - R).norm(), 1e-5);
}

TEST(PoseNetworkOutput, RefusesNonFiniteAndWrongCounts) {
  std::vector<float> out = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 100};
  out[4] = std::nanf("");
  auto nan = PoseFromNetworkOutput(out, PoseOutputLayout::kRotation9);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("non-finite"), std::string::npos);
  auto count = PoseFromNetworkOutput(std::vector<float>(7, 1.f), PoseOutputLayout::kRotation9);
  ASSERT_FALSE(count.ok());
  EXPECT_NE(count.status().message().find("12"), std::string::npos);
  auto zero = PoseFromNetworkOutput(std::vector<float>(12, 0.f), PoseOutputLayout::kRotation9);
  EXPECT_FALSE(zero.ok());
}

TEST(PoseNetworkLoad, MissingOrCorruptFilesFailWithAMessage) {
  ScratchDir dir;
  auto missing = PoseNetwork::Load(dir.File("nope.onnx"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("does not exist"), std::string::npos);

  // A model without its card.
  fs::copy_file(kModel, dir.File("lonely.onnx"));
  auto no_card = PoseNetwork::Load(dir.File("lonely.onnx"));
  ASSERT_FALSE(no_card.ok());
  EXPECT_NE(no_card.status().message().find("lonely.card.json"), std::string::npos);

  // A card that is not JSON, and one with a bad output layout.
  WriteText(dir.File("lonely.card.json"), "{ not json");
  auto bad_json = PoseNetwork::Load(dir.File("lonely.onnx"));
  ASSERT_FALSE(bad_json.ok());
  EXPECT_NE(bad_json.status().message().find("model card"), std::string::npos);
  nlohmann::json card = ReadJson(kModelDir + "/pose_net.card.json");
  card["output"]["layout"] = "quaternion";
  WriteText(dir.File("lonely.card.json"), card.dump());
  auto bad_layout = PoseNetwork::Load(dir.File("lonely.onnx"));
  ASSERT_FALSE(bad_layout.ok());
  EXPECT_NE(bad_layout.status().message().find("output.layout"), std::string::npos);

  // A card whose input size the model does not take.
  card = ReadJson(kModelDir + "/pose_net.card.json");
  card["input"]["size"] = card["input"]["size"].get<int>() + 32;
  WriteText(dir.File("lonely.card.json"), card.dump());
  auto bad_size = PoseNetwork::Load(dir.File("lonely.onnx"));
  ASSERT_FALSE(bad_size.ok());
  EXPECT_NE(bad_size.status().message().find("input.size"), std::string::npos) << bad_size.status().message();

  // A 6D card for the 12-output model: the output count disagrees.
  card = ReadJson(kModelDir + "/pose_net.card.json");
  card["output"]["layout"] = "r6t3";
  WriteText(dir.File("lonely.card.json"), card.dump());
  auto bad_count = PoseNetwork::Load(dir.File("lonely.onnx"));
  ASSERT_FALSE(bad_count.ok());
  EXPECT_NE(bad_count.status().message().find("gives 12 values"), std::string::npos) << bad_count.status().message();

  // A model file that is not ONNX, with a valid card.
  WriteText(dir.File("garbage.onnx"), std::string(4096, 'x'));
  fs::copy_file(kModelDir + "/pose_net.card.json", dir.File("garbage.card.json"));
  auto garbage = PoseNetwork::Load(dir.File("garbage.onnx"));
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.status().message().find("garbage.onnx"), std::string::npos);
}

TEST(PoseNetworkLoad, WrongImageSizeIsRefused) {
  auto net = PoseNetwork::Load(kModel);
  ASSERT_TRUE(net.ok()) << net.status().message();
  const int s = net->card().input_size;
  auto wrong = net->Predict(cv::Mat(s + 1, s, CV_8UC3, cv::Scalar::all(0)), std::nullopt);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("MakeStandardiser"), std::string::npos);
  auto grey = net->MakeInput(cv::Mat(s, s, CV_8UC1, cv::Scalar::all(0)));
  EXPECT_FALSE(grey.ok());
}

}  // namespace
}  // namespace twinlabel
