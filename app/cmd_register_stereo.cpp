#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "app/command.h"
#include "app/register_io.h"
#include "app/register_stereo.h"
#include "assets/calibration_io.h"
#include "assets/mesh_io.h"
#include "assets/stereo_frames.h"
#include "assets/twin_io.h"
#include "tracking/stereo_registration.h"

namespace twinlabel::app {
namespace {

namespace fs = std::filesystem;

struct StereoArgs {
  std::string left, right, calib, twin, init, roi, out, layout = "two-files";
  int64_t frame = 0;
  int dilate = 12;
  double max_distance = 4.0, min_depth = 20.0, max_depth = 500.0, trim = 0.8;
  int block_size = 5;
  bool left_on_odd = false, json = false;
};

bool IsImageFile(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".bmp" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" ||
         ext == ".ppm" || ext == ".pgm";
}

// The pair: two images, or frame N of one packed video or two videos.
StatusOr<StereoPair> ReadPair(const StereoArgs& a, StereoLayout layout) {
  if (IsImageFile(a.left)) {
    StereoPair pair;
    pair.left = cv::imread(a.left, cv::IMREAD_COLOR);
    if (pair.left.empty()) return Status::Error("cannot read the image " + a.left);
    if (layout == StereoLayout::kTwoFiles) {
      if (a.right.empty()) return Status::Error("--right is needed with --layout two-files");
      pair.right = cv::imread(a.right, cv::IMREAD_COLOR);
      if (pair.right.empty()) return Status::Error("cannot read the image " + a.right);
      return pair;
    }
    return SplitStereoFrame(pair.left, layout, a.left_on_odd);
  }
  StereoFramesOptions o;
  o.layout = layout;
  o.left_on_odd_rows = a.left_on_odd;
  auto frames = StereoFrames::Open(a.left, a.right, o);
  if (!frames.ok()) return frames.status();
  if (a.frame < 0 || a.frame >= (*frames)->frame_count())
    return Status::Error("--frame " + std::to_string(a.frame) + " is outside the video (" +
                         std::to_string((*frames)->frame_count()) + " frames)");
  return (*frames)->Frame(a.frame);
}

Status SaveCloud(const std::string& path, const StereoCloud& cloud) {
  TriangleMesh mesh;
  mesh.positions.reserve(cloud.points.size());
  for (const auto& p : cloud.points) mesh.positions.push_back(p.cast<float>());
  mesh.colors = cloud.colors;
  return SavePly(path, mesh);
}

int RunStereo(const StereoArgs& a) {
  auto layout = ParseStereoLayout(a.layout);
  if (!layout.ok()) return Fail(layout.status());
  auto pair = ReadPair(a, *layout);
  if (!pair.ok()) return Fail(pair.status());
  auto calibration = LoadCalibration(a.calib, pair->left.cols, pair->left.rows);
  if (!calibration.ok()) return Fail(calibration.status().WithContext(a.calib));
  if (!calibration->IsStereo())
    return Fail(a.calib + ": a mono calibration; stereo needs right_camera_matrix, R and T");
  auto twin = LoadTwin(a.twin);
  if (!twin.ok()) return Fail(twin.status().WithContext(a.twin));
  auto init = ReadPoseOfFrame(a.init, a.frame);
  if (!init.ok()) return Fail(init.status());
  cv::Mat roi;
  if (!a.roi.empty()) {
    roi = cv::imread(a.roi, cv::IMREAD_GRAYSCALE);
    if (roi.empty()) return Fail("cannot read the region of interest " + a.roi);
    if (roi.size() != pair->left.size())
      return Fail(a.roi + ": the region of interest is " + std::to_string(roi.cols) + "x" + std::to_string(roi.rows) +
                  ", the left image " + std::to_string(pair->left.cols) + "x" + std::to_string(pair->left.rows));
  }
  StereoRegistrationOptions o;
  o.mask_dilate_px = a.dilate;
  o.icp.max_correspondence_mm = a.max_distance;
  o.icp.trim_fraction = a.trim;
  o.cloud.min_depth_mm = a.min_depth;
  o.cloud.max_depth_mm = a.max_depth;
  o.cloud.match.block_size = a.block_size;
  if (*layout == StereoLayout::kRowInterlaced) o.cloud.rectify.output_height = 2 * pair->left.rows;
  if (!o.Check())
    return Fail("invalid options: --dilate >= 0, --max-distance > 0, 0 < --trim <= 1, 0 < --min-depth < "
                "--max-depth, --block-size odd 1..31");
  auto r = RegisterStereo(pair->left, pair->right, *calibration, *twin, *init, roi, o);
  if (!r.ok()) return Fail(r.status());
  if (!a.out.empty()) {
    if (Status s = SaveCloud(a.out, r->cloud); !s.ok()) return Fail(s.WithContext(a.out));
  }
  std::vector<double> z;
  for (const auto& p : r->cloud.points) z.push_back(p.z());
  std::sort(z.begin(), z.end());
  nlohmann::json doc = PoseJson(r->cam_from_twin);
  doc["cam_from_twin"] = PoseJson(r->cam_from_twin);
  doc["convention"] = "cam_from_twin; OpenCV left camera; X_cam = R * X_twin + t (mm)";
  doc["rmse"] = r->icp.rmse;
  doc["fitness"] = r->icp.fitness;
  doc["iterations"] = r->icp.iterations;
  doc["converged"] = r->icp.converged;
  doc["rmse_before"] = r->rmse_before;
  doc["fitness_before"] = r->fitness_before;
  doc["points"] = r->cloud.points.size();
  doc["icp_points"] = r->icp_points;
  doc["icp_voxel_mm"] = r->icp_voxel_mm;
  doc["mask_pixels"] = r->mask_pixels;
  doc["mask"] = a.roi.empty() ? "projected twin" : a.roi;
  doc["disparities"] = r->cloud.num_disparities;
  doc["baseline_mm"] = r->cloud.baseline_mm;
  if (!z.empty()) doc["depth_mm"] = {{"min", z.front()}, {"median", z[z.size() / 2]}, {"max", z.back()}};
  doc["moved_mm"] = TranslationDistance(r->cam_from_twin, *init);
  doc["rotated_deg"] = RotationDistance(r->cam_from_twin, *init) * 180.0 / M_PI;
  doc["time_ms"] = r->time_ms;
  doc["cloud_ms"] = r->cloud.time_ms;
  if (!a.out.empty()) doc["cloud_ply"] = a.out;
  doc["units"] = "mm";
  return PrintRegistration(doc, a.json);
}

}  // namespace

CLI::App* SetupRegisterStereo(CLI::App& register_command, std::function<int()>* run) {
  auto a = std::make_shared<StereoArgs>();
  CLI::App* sub = register_command.add_subcommand(
      "stereo", "twin -> stereo pair: SGBM point cloud in the twin's projected region, ICP from --init; prints "
                "cam_from_twin with rmse, fitness, iterations");
  sub->add_option("--left", a->left, "left image or video (or the packed video for side-by-side/top-bottom/interlaced)")
      ->required();
  sub->add_option("--right", a->right, "right image or video (two-files layout)");
  sub->add_option("--layout", a->layout, "two-files | side-by-side | top-bottom | interlaced")->capture_default_str();
  sub->add_flag("--left-on-odd-rows", a->left_on_odd, "interlaced: the left view is on the odd rows");
  sub->add_option("--frame", a->frame, "video frame (0-based); also picks that frame from a pose-track --init")
      ->capture_default_str();
  sub->add_option("--calib", a->calib, "stereo calibration (file or folder; R, T = right_from_left in mm)")->required();
  sub->add_option("--twin", a->twin, "twin description, folder or mesh")->required();
  sub->add_option("--init", a->init, "initial cam_from_twin: {\"R\": [9], \"t\": [3]} or a pose-track JSON")
      ->required();
  sub->add_option("--roi", a->roi, "8-bit mask image (left view): reconstruct here instead of the projected twin");
  sub->add_option("--dilate", a->dilate, "grow the projected twin region by this many pixels")->capture_default_str();
  sub->add_option("--max-distance", a->max_distance, "final ICP correspondence distance (mm; coarse passes x4, x2)")
      ->capture_default_str();
  sub->add_option("--trim", a->trim, "ICP keeps this fraction of the closest pairs")->capture_default_str();
  sub->add_option("--min-depth", a->min_depth, "nearest depth reconstructed (mm)")->capture_default_str();
  sub->add_option("--max-depth", a->max_depth, "farthest depth reconstructed (mm)")->capture_default_str();
  sub->add_option("--block-size", a->block_size, "SGBM block size (odd)")->capture_default_str();
  sub->add_option("--out", a->out, "write the point cloud (left camera frame, mm, coloured) as PLY");
  sub->add_flag("--json", a->json, "print one JSON document");
  *run = [a] { return RunStereo(*a); };
  return sub;
}

}  // namespace twinlabel::app
