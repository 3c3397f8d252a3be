#pragma once
// Burned-in overlays (console text, icons, a timestamp) do not move with the scene: their strong corners would pull
// features and descriptor matches off the tissue (a database view and a query sharing the same text agree on the
// view's old pose). StaticOverlay learns them from the video itself: a digital overlay repeats its pixels exactly
// from frame to frame, while whatever the camera sees changes, if only by sensor noise. Pixels that stay identical
// in nearly every frame and lie on strong edges of the time-averaged image form a mask that feature detection and
// re-acquisition leave out. Limit: noise-free footage from a camera that does not move for a long time would mask
// the still scene too (harmless while it stays still; it fades once it moves).
#include <opencv2/core.hpp>

namespace twinlabel {

struct StaticOverlayOptions {
  // Work at this fraction of the image size (small enough to be cheap, large enough to keep the sensor noise).
  double scale = 0.5;
  // A pixel is still in a frame when it differs from the previous frame by less than this (8-bit levels).
  double still_level = 1.5;
  // A pixel is overlay when still in at least this share of the frames compared, once `min_frames` were, and the
  // averaged image has a gradient of at least `min_edge` levels per pixel there.
  double still_share = 0.9;
  int min_frames = 30;
  double min_edge = 12.0;
  // Only every this-many-th frame fed is used (the compared frames are that far apart): the cost falls as much,
  // and an overlay stays identical over any distance.
  int every = 4;
  // The mask is grown by this many full-size pixels (a feature window around the overlay's edges).
  int grow_px = 9;
  bool Check() const;
};

class StaticOverlay {
 public:
  StaticOverlay(int width, int height, const StaticOverlayOptions& options = {});
  // Feeds the next grey frame of the video (full size; frames without content should not be fed).
  void Add(const cv::Mat& gray);
  // 0/255 CV_8U mask of the full image size (empty until enough moving frames were seen, or when nothing is static).
  const cv::Mat& Mask() const { return mask_; }
  int frames_compared() const { return compared_; }
  // Forgets the previous frame (after a gap: the next difference would span the interruption).
  void Break() {
    previous_.release();
    fed_ = 0;
  }

 private:
  void Update();

  int width_, height_;
  StaticOverlayOptions options_;
  cv::Mat previous_;  // reduced, CV_8U
  cv::Mat still_;     // CV_32S: compared frames in which the pixel was still
  cv::Mat sum_;       // CV_32F: sum of the reduced frames
  int frames_ = 0;
  int compared_ = 0;
  int fed_ = 0;
  int since_update_ = 0;
  cv::Mat mask_;
};

}  // namespace twinlabel
