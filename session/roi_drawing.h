#pragma once
// A region of interest drawn on the frame as a polygon: the Register tab reconstructs the stereo cloud inside it
// instead of inside the twin's projected region (for tissue the twin does not cover yet, or to keep out a tool).
// Vertices are raw (distorted) pixels of the left image, the geometry of the stereo cloud's mask, whichever view
// (undistorted or raw) the viewport shows while they are clicked. ImGui-free (tested).
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/camera_model.h"

namespace twinlabel {

struct RoiState {
  bool drawing = false;                   // clicks in the viewport add vertices
  std::vector<Eigen::Vector2d> vertices;  // raw left pixels
  bool closed = false;
  bool use = true;                        // reconstruct inside it (when closed)
  int64_t sequence_id = 0;                // the sequence it was drawn on (the same geometry on every frame)
};

// Starts a new polygon on a sequence (the old one is dropped).
void BeginRoi(RoiState& roi, int64_t sequence_id);
// Adds a vertex; a click within close_radius_px of the first vertex closes a polygon of 3+ vertices instead.
void AddRoiVertex(RoiState& roi, const Eigen::Vector2d& raw_px, double close_radius_px);
// Closes the polygon and stops drawing; false (nothing changes) with fewer than 3 vertices.
bool CloseRoi(RoiState& roi);
// Drops the last vertex (Backspace while drawing).
void UndoRoiVertex(RoiState& roi);
void ClearRoi(RoiState& roi);
// True when a closed polygon of this sequence is there and ticked for use.
bool RoiApplies(const RoiState& roi, int64_t sequence_id);
// The polygon filled as a CV_8U 0/255 mask of the raw image size; empty when not closed.
cv::Mat RoiMask(const RoiState& roi, int width, int height);
// Polygon area in raw pixels (shoelace), 0 when not closed.
double RoiAreaPx(const RoiState& roi);

// The raw (distorted) pixel of a pinhole pixel of the same camera, and back (CameraModel::UndistortPixel).
Eigen::Vector2d RawFromPinholePixel(const CameraModel& camera, const Eigen::Vector2d& pinhole_px);

}  // namespace twinlabel
