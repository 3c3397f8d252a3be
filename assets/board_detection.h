#pragma once
// Calibration boards (chessboard, ChArUco): the board description, corner detection in one image, and the scan of
// an image folder or a video for views of the board (frame sampling, blur and near-duplicate rejection).
// Pixels follow OpenCV (first pixel's centre at (0, 0)); board points are in mm on the board plane (z = 0).
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/job.h"
#include "core/status.h"

namespace twinlabel {

enum class BoardType { kChessboard, kCharuco };

// A calibration board. Chessboard: cols x rows inner corners. ChArUco: cols x rows squares (OpenCV's
// CharucoBoard::create(squaresX, squaresY, ...)), whose (cols-1) x (rows-1) inner corners are the points.
struct BoardSpec {
  BoardType type = BoardType::kChessboard;
  int cols = 0;
  int rows = 0;
  double square_mm = 0;
  double marker_mm = 0;        // ChArUco marker side
  std::string dictionary;      // ChArUco dictionary name, e.g. "DICT_5X5_100"
  int dictionary_id = -1;      // cv::aruco::PREDEFINED_DICTIONARY_NAME
  // Corner grid of the board: columns and rows of the points that are detected.
  int CornerCols() const { return type == BoardType::kChessboard ? cols : cols - 1; }
  int CornerRows() const { return type == BoardType::kChessboard ? rows : rows - 1; }
  int CornerCount() const { return CornerCols() * CornerRows(); }
  // The board point of corner `id` (row-major over the corner grid), mm, z = 0.
  cv::Point3f ObjectPoint(int id) const;
  // The canonical spec text, e.g. "chessboard:9x6:25".
  std::string ToString() const;
};

// The --board syntax, for help texts.
extern const char* const kBoardSpecSyntax;

// Parses "chessboard:COLSxROWS:SQUARE_MM" (inner corners) or "charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT"
// (squares; DICT an OpenCV predefined dictionary such as DICT_5X5_100, "DICT_" optional, any case).
StatusOr<BoardSpec> ParseBoardSpec(const std::string& text);

// The board as seen in one image: corner pixels (distorted) and their ids into the board's corner grid.
struct BoardView {
  std::string name;                       // file name, or "frame N" for a video
  int64_t frame_index = -1;               // 0-based image or frame number in the source
  std::vector<cv::Point2f> image_points;  // pixels
  std::vector<int> ids;                   // BoardSpec corner ids, one per image point
  double sharpness = 0;                   // variance of the Laplacian inside the board's bounding box
};

struct BoardDetectionOptions {
  // Images larger than this (longest side, px) are searched at this size; corners are refined at full size.
  int max_detection_side = 1024;
  // ChArUco views with fewer interpolated corners are not used.
  int min_charuco_corners = 6;
  // Half size (px) of the chessboard corners' cornerSubPix window; 0 = a quarter of the smallest corner spacing,
  // clamped to 2..11 (OpenCV's calibration sample uses 11 whatever the board's size in the image).
  int subpix_half_window = 0;
  bool Check() const;
};

// Finds the board in an 8-bit image (grey or BGR) with sub-pixel corners. False when the board is not found.
bool DetectBoard(const cv::Mat& image, const BoardSpec& spec, const BoardDetectionOptions& options, BoardView* view);

struct BoardScanOptions {
  BoardDetectionOptions detection;
  // Video: look at every Nth frame; 0 = so that about `target_samples` frames are looked at.
  int every = 0;
  int target_samples = 80;
  bool Check() const;
};

// One image or sampled frame of a scan and whether the board was found in it.
struct ScannedFrame {
  std::string name;
  int64_t index = 0;
  bool found = false;
  BoardView view;  // valid when found
};

// Everything a scan saw: the source, its image size, and each image (or sampled frame) in order.
struct BoardScan {
  std::string source;
  BoardSpec spec;
  bool is_video = false;
  int width = 0;
  int height = 0;
  int64_t source_frames = 0;  // images in the folder or frames in the video
  int every = 1;              // sampling step used (1 for folders)
  std::vector<ScannedFrame> frames;
  int Found() const;
};

// Reads an image folder (all images, natural order) or a video (every Nth frame) and detects the board in each.
// Fails on an unreadable source or image, and on an image whose size differs from the first (naming it).
StatusOr<BoardScan> ScanBoard(const std::string& path, const BoardSpec& spec, const BoardScanOptions& options,
                              Job* job = nullptr);
// The same for a list of image files (in the given order); `source` names them in messages.
StatusOr<BoardScan> ScanBoardImages(const std::vector<std::string>& files, const std::string& source,
                                    const BoardSpec& spec, const BoardScanOptions& options, Job* job = nullptr);

struct ViewSelectionOptions {
  // Video only: a view sharper than this fraction of the median sharpness of the found views is kept (blur test).
  double min_sharpness_ratio = 0.35;
  // Video only: a view whose corners moved less than this fraction of the image diagonal (mean, px) from the last
  // taken view is a near-duplicate.
  double min_motion_fraction = 0.02;
  // At most this many views are taken (evenly thinned); 0 = no limit, else at least 2.
  int max_views = 40;
  bool Check() const;
};

// Which frames of a scan are taken as views, and why each other one is not.
struct ViewChoice {
  bool taken = false;
  std::string reason;  // empty when taken
};

// Picks the views of a mono scan: found boards, minus blurred frames and near-duplicates for videos.
std::vector<ViewChoice> SelectViews(const BoardScan& scan, const ViewSelectionOptions& options);
// Picks stereo pairs (frame i of the left with frame i of the right): the board must be found in both; the blur
// test applies to either view and the duplicate test to the left one. The scans must have the same frame count.
std::vector<ViewChoice> SelectStereoPairs(const BoardScan& left, const BoardScan& right,
                                          const ViewSelectionOptions& options);

// Mean displacement (px) between the corners two views share; +inf with fewer than 4 in common. Chessboard views
// are also compared with one of them turned by 180 degrees (the detector may number a board either way).
double MeanCornerDisplacement(const BoardView& a, const BoardView& b, const BoardSpec& spec);

}  // namespace twinlabel
