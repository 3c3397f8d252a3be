// twinlabel calibrate: mono or stereo camera calibration from a folder of images or a video of a board.
#include <filesystem>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "app/progress.h"
#include "assets/board_detection.h"
#include "assets/camera_calibration.h"

namespace twinlabel::app {
namespace {

namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string left;
  std::string right;
  std::string board;
  std::string out;
  bool json = false;
  int every = 0;
  int max_views = 40;
  int dist_coeffs = 5;
  bool fix_aspect = false;
  bool zero_tangent = false;
};

// "calib.yaml" -> "calib.coverage.png" (and "calib.coverage.right.png").
std::string CoveragePath(const std::string& out, const std::string& suffix) {
  fs::path p(out);
  return (p.parent_path() / (p.stem().string() + ".coverage" + suffix + ".png")).string();
}

// The views a selection took, in scan order.
std::vector<BoardView> TakenViews(const BoardScan& scan, const std::vector<ViewChoice>& choice) {
  std::vector<BoardView> views;
  for (size_t i = 0; i < scan.frames.size(); ++i)
    if (choice[i].taken) views.push_back(scan.frames[i].view);
  return views;
}

nlohmann::json RoundTo(double v, double digits = 1e6) { return std::round(v * digits) / digits; }

// Every scanned frame: its RMS when it was in the solve, whether it was kept, and why not.
nlohmann::json ViewList(const BoardScan& scan, const std::vector<ViewChoice>& choice,
                        const std::vector<ViewQuality>& quality) {
  nlohmann::json list = nlohmann::json::array();
  size_t q = 0;
  for (size_t i = 0; i < scan.frames.size(); ++i) {
    nlohmann::json v = {{"name", scan.frames[i].name}, {"found", scan.frames[i].found}};
    if (choice[i].taken && q < quality.size()) {
      const ViewQuality& vq = quality[q++];
      v["rms"] = RoundTo(vq.rms_px);
      v["points"] = vq.points;
      v["kept"] = vq.kept;
      v["reason"] = vq.reason;
    } else {
      v["rms"] = nullptr;
      v["kept"] = false;
      v["reason"] = choice[i].reason;
    }
    list.push_back(v);
  }
  return list;
}

nlohmann::json CameraJson(const MonoCalibrationResult& r) {
  return {{"fx", r.camera.fx}, {"fy", r.camera.fy}, {"cx", r.camera.cx}, {"cy", r.camera.cy},
          {"dist", r.camera.Distortion()}, {"rms", r.rms_px}, {"rms_first_solve", r.first_rms_px},
          {"outlier_threshold_px", r.outlier_threshold_px}, {"views_used", r.views_used}};
}

std::string NoBoardMessage(const BoardScan& scan) {
  return "no board corners found in any of the " + std::to_string(scan.frames.size()) +
         (scan.is_video ? " sampled frames of " : " images of ") + scan.source + " (board " + scan.spec.ToString() +
         (scan.spec.type == BoardType::kChessboard
              ? ": COLSxROWS counts inner corners, e.g. 9x6 for a board of 10x7 squares)"
              : ": COLSxROWS counts squares; check the dictionary)");
}

void PrintHumanSummary(const nlohmann::json& doc) {
  nlohmann::json summary = doc;
  for (const char* key : {"views", "pairs"}) summary.erase(key);
  if (summary.contains("right")) summary["right"].erase("views");
  PrintHuman(summary);
  auto print_views = [](const std::string& title, const nlohmann::json& views) {
    std::cout << title << ":\n";
    for (const auto& v : views) {
      std::cout << "  " << v["name"].get<std::string>() << ": ";
      if (!v["rms"].is_null()) std::cout << cv::format("%.3f px ", v["rms"].get<double>());
      std::cout << (v["kept"].get<bool>() ? "kept" : "not used");
      if (!v["reason"].get<std::string>().empty()) std::cout << " (" << v["reason"].get<std::string>() << ")";
      std::cout << "\n";
    }
  };
  print_views(doc.contains("right") ? "left views" : "views", doc["views"]);
  if (doc.contains("right")) print_views("right views", doc["right"]["views"]);
  if (doc.contains("pairs")) print_views("stereo pairs", doc["pairs"]);
  std::cout.flush();
}

int Run(const CalibrateArgs& a) {
  auto spec = ParseBoardSpec(a.board);
  if (!spec.ok()) {
    std::cerr << "twinlabel: --board: " << spec.status().message() << std::endl;
    return kExitUsage;
  }
  if (a.max_views > 0 && a.max_views < 3) {
    std::cerr << "twinlabel: --max-views must be 0 (all) or at least 3, the fewest views a calibration uses"
              << std::endl;
    return kExitUsage;
  }
  const fs::path out_dir = fs::absolute(a.out).parent_path();
  if (!fs::is_directory(out_dir)) return Fail("cannot write " + a.out + ": the folder " + out_dir.string() +
                                              " does not exist");
  const bool stereo = !a.right.empty();
  BoardScanOptions scan_options;
  scan_options.every = a.every;
  ViewSelectionOptions select_options;
  select_options.max_views = a.max_views;
  CameraCalibrationOptions calib_options;
  calib_options.num_dist = a.dist_coeffs;
  calib_options.fix_aspect_ratio = a.fix_aspect;
  calib_options.zero_tangent = a.zero_tangent;

  Job job("calibrate");
  StatusOr<BoardScan> left = Status::Error("not scanned"), right = Status::Error("not scanned");
  {
    ProgressPrinter progress(job, "calibrate: detecting the board");
    left = ScanBoard(a.left, *spec, scan_options, &job);
    if (left.ok() && stereo) right = ScanBoard(a.right, *spec, scan_options, &job);
  }
  if (!left.ok()) return Fail(left.status());
  if (stereo && !right.ok()) return Fail(right.status());
  if (left->Found() == 0) return Fail(NoBoardMessage(*left));
  if (stereo && right->Found() == 0) return Fail(NoBoardMessage(*right));
  if (stereo) {
    if (left->source_frames != right->source_frames || left->frames.size() != right->frames.size())
      return Fail("the left and right views do not pair up: " + a.left + " has " +
                  std::to_string(left->source_frames) + (left->is_video ? " frames" : " images") + ", " + a.right +
                  " has " + std::to_string(right->source_frames) + (right->is_video ? " frames" : " images") +
                  " (image or frame i of one is paired with image or frame i of the other)");
    if (left->width != right->width || left->height != right->height)
      return Fail("the left images are " + std::to_string(left->width) + "x" + std::to_string(left->height) +
                  ", the right ones " + std::to_string(right->width) + "x" + std::to_string(right->height));
  }
  const cv::Size size(left->width, left->height);
  const std::vector<ViewChoice> left_choice = SelectViews(*left, select_options);
  const std::vector<BoardView> left_views = TakenViews(*left, left_choice);
  auto found_note = [](const BoardScan& s, const std::vector<BoardView>& taken) {
    return " (board found in " + std::to_string(s.Found()) + " of " + std::to_string(s.frames.size()) +
           (s.is_video ? " sampled frames" : " images") + " of " + s.source + ", " + std::to_string(taken.size()) +
           " taken)";
  };

  nlohmann::json doc;
  doc["stereo"] = stereo;
  doc["board"] = spec->ToString();
  doc["image_width"] = size.width;
  doc["image_height"] = size.height;
  std::vector<std::pair<std::string, cv::Mat>> pictures;
  Status written = Status::Ok();
  if (!stereo) {
    auto result = CalibrateMono(left_views, *spec, size, calib_options);
    if (!result.ok()) return Fail(result.status().message() + found_note(*left, left_views));
    doc.update(CameraJson(*result));
    doc["views_found"] = left->Found();
    doc["frames_scanned"] = left->frames.size();
    if (left->is_video) doc["every"] = left->every;
    doc["views"] = ViewList(*left, left_choice, result->views);
    pictures.emplace_back(CoveragePath(a.out, ""), DrawCoverage(size, left_views, result->views));
    for (const auto& [path, image] : pictures) {
      if (Status s = WriteImageAtomic(path, image); !s.ok()) return Fail(s);
    }
    written = WriteMonoCalibration(a.out, *result, *spec);
  } else {
    const std::vector<ViewChoice> right_choice = SelectViews(*right, select_options);
    const std::vector<BoardView> right_views = TakenViews(*right, right_choice);
    const std::vector<ViewChoice> pair_choice = SelectStereoPairs(*left, *right, select_options);
    std::vector<std::pair<BoardView, BoardView>> pairs;
    for (size_t i = 0; i < pair_choice.size(); ++i)
      if (pair_choice[i].taken) pairs.emplace_back(left->frames[i].view, right->frames[i].view);
    auto result = CalibrateStereo(left_views, right_views, pairs, *spec, size, calib_options);
    if (!result.ok()) {
      const std::string msg = result.status().message();
      const bool is_right = msg.rfind("right camera", 0) == 0;
      const bool is_left = msg.rfind("left camera", 0) == 0;
      return Fail(msg + (is_right  ? found_note(*right, right_views)
                         : is_left ? found_note(*left, left_views)
                                   : " (" + std::to_string(pairs.size()) + " pairs with the board in both views)"));
    }
    doc.update(CameraJson(result->left));
    doc["views_found"] = left->Found();
    doc["frames_scanned"] = left->frames.size();
    if (left->is_video) doc["every"] = left->every;
    doc["views"] = ViewList(*left, left_choice, result->left.views);
    nlohmann::json r = CameraJson(result->right);
    r["views_found"] = right->Found();
    r["views"] = ViewList(*right, right_choice, result->right.views);
    doc["right"] = r;
    doc["stereo_rms"] = result->rms_px;
    doc["pairs_found"] = std::count_if(pair_choice.begin(), pair_choice.end(),
                                       [](const ViewChoice& c) { return c.taken; });
    doc["pairs_used"] = result->pairs_used;
    doc["pairs_outlier_threshold_px"] = result->outlier_threshold_px;
    doc["pairs"] = ViewList(*left, pair_choice, result->pairs);
    doc["baseline_mm"] = result->baseline_mm;
    const Eigen::Matrix3d R = result->right_from_left.RotationMatrix();
    const Eigen::Vector3d& t = result->right_from_left.translation;
    doc["R"] = {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
    doc["T"] = {t.x(), t.y(), t.z()};
    pictures.emplace_back(CoveragePath(a.out, ""), DrawCoverage(size, left_views, result->left.views));
    pictures.emplace_back(CoveragePath(a.out, ".right"), DrawCoverage(size, right_views, result->right.views));
    for (const auto& [path, image] : pictures) {
      if (Status s = WriteImageAtomic(path, image); !s.ok()) return Fail(s);
    }
    written = WriteStereoCalibration(a.out, *result, *spec);
  }
  if (!written.ok()) {
    std::error_code ignored;
    for (const auto& [path, image] : pictures) fs::remove(path, ignored);
    return Fail(written);
  }
  doc["out"] = a.out;
  doc["coverage"] = pictures[0].first;
  if (stereo) doc["coverage_right"] = pictures[1].first;
  if (a.json) PrintJson(doc); else PrintHumanSummary(doc);
  return kExitOk;
}

}  // namespace

void SetupCalibrate(CLI::App& command, Runner& run) {
  auto a = std::make_shared<CalibrateArgs>();
  command.add_option("SOURCE", a->left, "folder of board images (natural order) or a video of the board; the "
                                        "left camera for stereo")->required();
  command.add_option("--board", a->board, std::string("the board: ") + kBoardSpecSyntax)->required();
  command.add_option("--out", a->out,
                     "calibration YAML to write (OpenCV FileStorage: camera_matrix, distortion_coefficients, "
                     "image_width, image_height; stereo adds right_*, R, T (right_from_left, mm), R1 R2 P1 P2 Q); "
                     "the coverage picture goes to OUT's stem + .coverage.png")->required();
  command.add_option("--right", a->right,
                     "the right camera's folder or video: stereo calibration (image or sampled frame i of each "
                     "side form a pair)");
  command.add_option("--every", a->every, "video: look at every Nth frame (default: about 80 frames in all)")
      ->check(CLI::NonNegativeNumber);
  command.add_option("--max-views", a->max_views, "at most this many views in the solve, evenly thinned; 0 = all")
      ->check(CLI::NonNegativeNumber)->default_val(40);
  command.add_option("--dist-coeffs", a->dist_coeffs,
                     "distortion model: 4 (k1 k2 p1 p2), 5 (+ k3) or 8 (rational)")
      ->check(CLI::IsMember({4, 5, 8}))->default_val(5);
  command.add_flag("--fix-aspect", a->fix_aspect, "solve one focal length (fx = fy)");
  command.add_flag("--zero-tangent", a->zero_tangent, "fix the tangential distortion p1 = p2 = 0");
  command.add_flag("--json", a->json, "print one JSON document on stdout");
  command.footer(
      "Views whose RMS reprojection error is an outlier (above median + 3 x 1.4826 x MAD, 2 x median and 0.5 px) "
      "are dropped and the camera calibrated again; each is listed with the reason. Video frames that are blurred "
      "(Laplacian variance of the board region under 0.35 x the median) or near-duplicates of the last taken view "
      "(corners moved under 2 % of the image diagonal) are skipped. Nothing is written when the calibration fails.");
  run = [a]() { return Run(*a); };
}

}  // namespace twinlabel::app
