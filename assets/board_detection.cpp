#include "assets/board_detection.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/image_sequence.h"
#include "assets/video_source.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

const std::map<std::string, int>& DictionaryNames() {
  static const std::map<std::string, int> names = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},       {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},     {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},       {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},     {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},       {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},     {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},       {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},     {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16H5", cv::aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25H9", cv::aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36H10", cv::aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36H11", cv::aruco::DICT_APRILTAG_36h11},
  };
  return names;
}

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t end = text.find(sep, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return parts;
}

bool ParsePositive(const std::string& text, double* value) {
  if (text.empty()) return false;
  size_t used = 0;
  try {
    *value = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size() && std::isfinite(*value) && *value > 0;
}

bool ParseGrid(const std::string& text, int* cols, int* rows) {
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return false;
  const std::string a = text.substr(0, x), b = text.substr(x + 1);
  auto whole = [](const std::string& s, int* v) {
    if (s.empty() || s.size() > 4 || !std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit(c); }))
      return false;
    *v = std::stoi(s);
    return true;
  };
  return whole(a, cols) && whole(b, rows);
}

cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const BoardSpec& spec) {
  return cv::aruco::CharucoBoard::create(spec.cols, spec.rows, static_cast<float>(spec.square_mm),
                                         static_cast<float>(spec.marker_mm),
                                         cv::aruco::getPredefinedDictionary(spec.dictionary_id));
}

cv::Mat ToGrey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

// Smallest distance between neighbouring corners of a chessboard detection (px), to size the refinement window.
double MinCornerSpacing(const std::vector<cv::Point2f>& corners, int cols, int rows) {
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const cv::Point2f p = corners[r * cols + c];
      if (c + 1 < cols) best = std::min(best, cv::norm(corners[r * cols + c + 1] - p));
      if (r + 1 < rows) best = std::min(best, cv::norm(corners[(r + 1) * cols + c] - p));
    }
  }
  return best;
}

double Sharpness(const cv::Mat& grey, const std::vector<cv::Point2f>& points) {
  cv::Rect box = cv::boundingRect(points) & cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.width < 3 || box.height < 3) return 0;
  cv::Mat lap;
  cv::Laplacian(grey(box), lap, CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(lap, mean, stddev);
  return stddev[0] * stddev[0];
}

bool DetectChessboard(const cv::Mat& grey, const cv::Mat& small, double scale, const BoardSpec& spec,
                      const BoardDetectionOptions& options, BoardView* view) {
  const cv::Size pattern(spec.cols, spec.rows);
  std::vector<cv::Point2f> corners;
  bool found = cv::findChessboardCorners(
      small, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!found) found = cv::findChessboardCornersSB(small, pattern, corners, cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!found || static_cast<int>(corners.size()) != spec.CornerCount()) return false;
  for (cv::Point2f& p : corners) p = cv::Point2f(static_cast<float>((p.x + 0.5) / scale - 0.5),
                                                 static_cast<float>((p.y + 0.5) / scale - 0.5));
  // A window of about a quarter of a square: large enough to average noise, small enough not to reach the
  // neighbouring corners.
  const double spacing = MinCornerSpacing(corners, spec.cols, spec.rows);
  const int half = options.subpix_half_window > 0
                       ? options.subpix_half_window
                       : std::clamp(static_cast<int>(std::lround(0.25 * spacing)), 2, 11);
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001));
  view->image_points = corners;
  view->ids.resize(corners.size());
  for (size_t i = 0; i < corners.size(); ++i) view->ids[i] = static_cast<int>(i);
  return true;
}

bool DetectCharuco(const cv::Mat& grey, const cv::Mat& small, double scale, const BoardSpec& spec,
                   const BoardDetectionOptions& options, BoardView* view) {
  cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharucoBoard(spec);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(small, board->dictionary, marker_corners, marker_ids);
  if (marker_ids.empty()) return false;
  for (auto& marker : marker_corners)
    for (cv::Point2f& p : marker)
      p = cv::Point2f(static_cast<float>((p.x + 0.5) / scale - 0.5), static_cast<float>((p.y + 0.5) / scale - 0.5));
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids);
  if (static_cast<int>(ids.size()) < options.min_charuco_corners) return false;
  if (cv::aruco::testCharucoCornersCollinear(board, ids)) return false;
  view->image_points = corners;
  view->ids = ids;
  return true;
}

}  // namespace

const char* const kBoardSpecSyntax =
    "chessboard:COLSxROWS:SQUARE_MM (COLS x ROWS inner corners, e.g. chessboard:9x6:25) or "
    "charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT (COLS x ROWS squares, OpenCV's CharucoBoard layout; DICT e.g. "
    "DICT_5X5_100, DICT_4X4_50, DICT_ARUCO_ORIGINAL; e.g. charuco:11x8:15:11:DICT_5X5_100)";

cv::Point3f BoardSpec::ObjectPoint(int id) const {
  const int c = id % CornerCols(), r = id / CornerCols();
  // ChArUco's inner corners start one square in from the board's corner, as CharucoBoard places them.
  const double offset = type == BoardType::kCharuco ? square_mm : 0.0;
  return cv::Point3f(static_cast<float>(offset + c * square_mm), static_cast<float>(offset + r * square_mm), 0.f);
}

std::string BoardSpec::ToString() const {
  auto num = [](double v) {
    std::string s = cv::format("%.6g", v);
    return s;
  };
  const std::string grid = std::to_string(cols) + "x" + std::to_string(rows);
  if (type == BoardType::kChessboard) return "chessboard:" + grid + ":" + num(square_mm);
  return "charuco:" + grid + ":" + num(square_mm) + ":" + num(marker_mm) + ":" + dictionary;
}

StatusOr<BoardSpec> ParseBoardSpec(const std::string& text) {
  const std::vector<std::string> parts = Split(text, ':');
  std::string kind = parts[0];
  std::transform(kind.begin(), kind.end(), kind.begin(), [](unsigned char c) { return std::tolower(c); });
  const std::string usage = "; expected " + std::string(kBoardSpecSyntax);
  BoardSpec spec;
  if (kind == "chessboard") {
    if (parts.size() != 3) return Status::Error("board '" + text + "' has " + std::to_string(parts.size()) +
                                                " fields, a chessboard has 3" + usage);
    spec.type = BoardType::kChessboard;
  } else if (kind == "charuco") {
    if (parts.size() != 5) return Status::Error("board '" + text + "' has " + std::to_string(parts.size()) +
                                                " fields, a ChArUco board has 5" + usage);
    spec.type = BoardType::kCharuco;
  } else {
    return Status::Error("unknown board type '" + parts[0] + "'" + usage);
  }
  if (!ParseGrid(parts[1], &spec.cols, &spec.rows))
    return Status::Error("board size '" + parts[1] + "' is not COLSxROWS (e.g. 9x6)" + usage);
  const int min_side = spec.type == BoardType::kChessboard ? 2 : 3;
  if (spec.cols < min_side || spec.rows < min_side || spec.cols > 200 || spec.rows > 200)
    return Status::Error("board size " + parts[1] + " is out of range: each side needs " + std::to_string(min_side) +
                         (spec.type == BoardType::kChessboard ? " to 200 inner corners" : " to 200 squares"));
  if (!ParsePositive(parts[2], &spec.square_mm))
    return Status::Error("square size '" + parts[2] + "' is not a positive number of mm" + usage);
  if (spec.type == BoardType::kCharuco) {
    if (!ParsePositive(parts[3], &spec.marker_mm))
      return Status::Error("marker size '" + parts[3] + "' is not a positive number of mm" + usage);
    if (spec.marker_mm >= spec.square_mm)
      return Status::Error("the ChArUco marker (" + parts[3] + " mm) must be smaller than the square (" + parts[2] +
                           " mm)");
    std::string dict = parts[4];
    std::transform(dict.begin(), dict.end(), dict.begin(), [](unsigned char c) { return std::toupper(c); });
    if (dict.rfind("DICT_", 0) != 0) dict = "DICT_" + dict;
    const auto it = DictionaryNames().find(dict);
    if (it == DictionaryNames().end()) {
      std::string known;
      for (const auto& [name, id] : DictionaryNames()) known += (known.empty() ? "" : ", ") + name;
      return Status::Error("unknown ArUco dictionary '" + parts[4] + "' (known: " + known + ")");
    }
    spec.dictionary = it->first;
    spec.dictionary_id = it->second;
    const int markers = (spec.cols * spec.rows) / 2;
    const int available = cv::aruco::getPredefinedDictionary(spec.dictionary_id)->bytesList.rows;
    if (markers > available)
      return Status::Error("a " + parts[1] + " ChArUco board needs " + std::to_string(markers) + " markers, " +
                           spec.dictionary + " has " + std::to_string(available));
  }
  return spec;
}

bool BoardDetectionOptions::Check() const {
  return max_detection_side >= 64 && min_charuco_corners >= 4 && subpix_half_window >= 0;
}

bool DetectBoard(const cv::Mat& image, const BoardSpec& spec, const BoardDetectionOptions& options, BoardView* view) {
  if (image.empty() || image.depth() != CV_8U) return false;
  const cv::Mat grey = ToGrey(image);
  const int side = std::max(grey.cols, grey.rows);
  double scale = 1.0;
  cv::Mat small = grey;
  if (side > options.max_detection_side) {
    scale = static_cast<double>(options.max_detection_side) / side;
    cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  }
  view->image_points.clear();
  view->ids.clear();
  const bool found = spec.type == BoardType::kChessboard ? DetectChessboard(grey, small, scale, spec, options, view)
                                                         : DetectCharuco(grey, small, scale, spec, options, view);
  if (!found) return false;
  std::vector<cv::Point2f> small_points;
  for (const cv::Point2f& p : view->image_points) small_points.emplace_back(p * static_cast<float>(scale));
  view->sharpness = Sharpness(small, small_points);
  return true;
}

bool BoardScanOptions::Check() const { return detection.Check() && every >= 0 && target_samples >= 1; }

int BoardScan::Found() const {
  return static_cast<int>(std::count_if(frames.begin(), frames.end(), [](const ScannedFrame& f) { return f.found; }));
}

namespace {

// Detects the board in `image` and appends the frame to `scan`.
void DetectInto(const cv::Mat& image, const std::string& name, int64_t index, const BoardScanOptions& options,
                BoardScan* scan, Job* job) {
  ScannedFrame frame;
  frame.name = name;
  frame.index = index;
  frame.view.name = name;
  frame.view.frame_index = index;
  frame.found = DetectBoard(image, scan->spec, options.detection, &frame.view);
  scan->frames.push_back(std::move(frame));
  if (job) {
    job->Advance();
    job->SetStatusText(fs::path(scan->source).filename().string() + ": " + name + ", " +
                       std::to_string(scan->Found()) + " boards");
  }
}

}  // namespace

StatusOr<BoardScan> ScanBoardImages(const std::vector<std::string>& files, const std::string& source,
                                    const BoardSpec& spec, const BoardScanOptions& options, Job* job) {
  if (!options.Check()) throw std::invalid_argument("ScanBoardImages: bad options");
  BoardScan scan;
  scan.source = source;
  scan.spec = spec;
  scan.source_frames = static_cast<int64_t>(files.size());
  if (files.empty()) return Status::Error(source + ": no images");
  if (job) job->SetTotal(job->total() + scan.source_frames);
  for (size_t i = 0; i < files.size(); ++i) {
    if (job && job->IsCancelRequested()) return CancelledStatus();
    const std::string& file = files[i];
    const std::string name = fs::path(file).filename().string();
    cv::Mat image;
    try {
      image = cv::imread(file, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
      return Status::Error(file + ": cannot read the image (" + e.err + ")");
    }
    if (image.empty()) return Status::Error(file + ": cannot read the image");
    if (i == 0) {
      scan.width = image.cols;
      scan.height = image.rows;
    } else if (image.cols != scan.width || image.rows != scan.height) {
      return Status::Error(file + " is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                           " but the first image, " + fs::path(files[0]).filename().string() + ", is " +
                           std::to_string(scan.width) + "x" + std::to_string(scan.height) +
                           "; all images of a calibration must have one size");
    }
    DetectInto(image, name, static_cast<int64_t>(i), options, &scan, job);
  }
  return scan;
}

StatusOr<BoardScan> ScanBoard(const std::string& path, const BoardSpec& spec, const BoardScanOptions& options,
                              Job* job) {
  if (!options.Check()) throw std::invalid_argument("ScanBoard: bad options");
  std::error_code ec;
  if (!fs::exists(path, ec)) return Status::Error(path + ": no such file or folder");
  if (fs::is_directory(path, ec)) {
    auto files = ListImageSequence(path);
    if (!files.ok()) return files.status().WithContext(path);
    return ScanBoardImages(*files, path, spec, options, job);
  }
  BoardScan scan;
  scan.source = path;
  scan.spec = spec;
  VideoOpenOptions video_options;
  video_options.grey = true;
  video_options.cache_bytes = size_t(64) << 20;
  auto video = VideoSource::Open(path, video_options);
  if (!video.ok()) return video.status().WithContext(path);
  const VideoInfo& info = (*video)->info();
  scan.is_video = !info.is_image_sequence;
  scan.width = info.width;
  scan.height = info.height;
  scan.source_frames = info.frame_count;
  if (info.frame_count <= 0) return Status::Error(path + ": the video has no decodable frames");
  scan.every = options.every > 0 ? options.every
                                 : std::max<int>(1, static_cast<int>((info.frame_count + options.target_samples - 1) /
                                                                     options.target_samples));
  if (job) job->SetTotal(job->total() + (info.frame_count + scan.every - 1) / scan.every);
  for (int64_t i = 0; i < info.frame_count; i += scan.every) {
    if (job && job->IsCancelRequested()) return CancelledStatus();
    auto frame = (*video)->Frame(i);
    if (!frame.ok()) return frame.status().WithContext(path + " frame " + std::to_string(i));
    if (frame->cols != scan.width || frame->rows != scan.height)
      return Status::Error(path + " frame " + std::to_string(i) + " is " + std::to_string(frame->cols) + "x" +
                           std::to_string(frame->rows) + ", the video is " + std::to_string(scan.width) + "x" +
                           std::to_string(scan.height));
    DetectInto(*frame, "frame " + std::to_string(i), i, options, &scan, job);
  }
  return scan;
}

bool ViewSelectionOptions::Check() const {
  return min_sharpness_ratio >= 0 && min_sharpness_ratio < 1 && min_motion_fraction >= 0 &&
         (max_views == 0 || max_views >= 2);
}

double MeanCornerDisplacement(const BoardView& a, const BoardView& b, const BoardSpec& spec) {
  std::map<int, cv::Point2f> by_id;
  for (size_t i = 0; i < b.ids.size(); ++i) by_id[b.ids[i]] = b.image_points[i];
  auto mean_for = [&](bool turned) {
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < a.ids.size(); ++i) {
      const int id = turned ? spec.CornerCount() - 1 - a.ids[i] : a.ids[i];
      const auto it = by_id.find(id);
      if (it == by_id.end()) continue;
      sum += cv::norm(it->second - a.image_points[i]);
      ++n;
    }
    return n >= 4 ? sum / n : std::numeric_limits<double>::infinity();
  };
  double d = mean_for(false);
  if (spec.type == BoardType::kChessboard) d = std::min(d, mean_for(true));
  return d;
}

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Shared by the mono and stereo selection: `found[i]` frames with a board, `sharpness[i]` their (weakest) sharpness,
// `reference[i]` the view the duplicate test compares.
std::vector<ViewChoice> Select(const std::vector<std::string>& not_found_reason, const std::vector<double>& sharpness,
                               const std::vector<const BoardView*>& reference, bool video, int width, int height,
                               const BoardSpec& spec, const ViewSelectionOptions& options) {
  const size_t n = reference.size();
  std::vector<ViewChoice> choice(n);
  std::vector<double> found_sharpness;
  for (size_t i = 0; i < n; ++i)
    if (not_found_reason[i].empty()) found_sharpness.push_back(sharpness[i]);
  const double median_sharpness = Median(found_sharpness);
  const double min_motion = options.min_motion_fraction * std::hypot(width, height);
  const BoardView* last = nullptr;
  std::string last_name;
  std::vector<size_t> taken;
  for (size_t i = 0; i < n; ++i) {
    if (!not_found_reason[i].empty()) {
      choice[i].reason = not_found_reason[i];
      continue;
    }
    if (video && sharpness[i] < options.min_sharpness_ratio * median_sharpness) {
      choice[i].reason = cv::format("blurred (sharpness %.1f < %.2f x median %.1f)", sharpness[i],
                                    options.min_sharpness_ratio, median_sharpness);
      continue;
    }
    if (video && last != nullptr) {
      const double moved = MeanCornerDisplacement(*reference[i], *last, spec);
      if (moved < min_motion) {
        choice[i].reason = cv::format("near-duplicate of %s (corners moved %.1f px < %.1f px)", last_name.c_str(),
                                      moved, min_motion);
        continue;
      }
    }
    choice[i].taken = true;
    last = reference[i];
    last_name = reference[i]->name;
    taken.push_back(i);
  }
  if (options.max_views > 0 && static_cast<int>(taken.size()) > options.max_views) {
    std::vector<bool> keep(taken.size(), false);
    for (int k = 0; k < options.max_views; ++k)
      keep[static_cast<size_t>(std::llround(k * (taken.size() - 1.0) / (options.max_views - 1.0)))] = true;
    for (size_t k = 0; k < taken.size(); ++k) {
      if (keep[k]) continue;
      choice[taken[k]].taken = false;
      choice[taken[k]].reason = "thinned (more than " + std::to_string(options.max_views) + " views)";
    }
  }
  return choice;
}

}  // namespace

std::vector<ViewChoice> SelectViews(const BoardScan& scan, const ViewSelectionOptions& options) {
  if (!options.Check()) throw std::invalid_argument("SelectViews: bad options");
  std::vector<std::string> reason;
  std::vector<double> sharpness;
  std::vector<const BoardView*> reference;
  for (const ScannedFrame& f : scan.frames) {
    reason.push_back(f.found ? "" : "no board found");
    sharpness.push_back(f.view.sharpness);
    reference.push_back(&f.view);
  }
  return Select(reason, sharpness, reference, scan.is_video, scan.width, scan.height, scan.spec, options);
}

std::vector<ViewChoice> SelectStereoPairs(const BoardScan& left, const BoardScan& right,
                                          const ViewSelectionOptions& options) {
  if (!options.Check()) throw std::invalid_argument("SelectStereoPairs: bad options");
  if (left.frames.size() != right.frames.size())
    throw std::invalid_argument("SelectStereoPairs: the scans differ in frame count");
  std::vector<std::string> reason;
  std::vector<double> sharpness;
  std::vector<const BoardView*> reference;
  for (size_t i = 0; i < left.frames.size(); ++i) {
    const ScannedFrame &l = left.frames[i], &r = right.frames[i];
    reason.push_back(l.found && r.found ? ""
                     : !l.found && !r.found ? "no board found in either view"
                     : !l.found            ? "no board found in the left view"
                                           : "no board found in the right view");
    // Blur: the pair is as sharp as its weaker view.
    sharpness.push_back(std::min(l.view.sharpness, r.view.sharpness));
    reference.push_back(&l.view);
  }
  return Select(reason, sharpness, reference, left.is_video, left.width, left.height, left.spec, options);
}

}  // namespace twinlabel
