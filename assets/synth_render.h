#pragma once
// Renders frames of a synthetic scene: rasterizes twin, cavity and instrument together with the core rasterizer,
// shades each pixel from a solid texture at its surface point (Lambert + specular from a light at the camera,
// distance and radial fall-off), applies lens distortion with cv::remap, optical blur and sensor noise.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "assets/synth_scene.h"
#include "assets/synth_texture.h"
#include "core/rasterizer.h"
#include "core/twin.h"

namespace twinlabel {

// Label values besides twin structure indices (0 .. structures - 1).
inline constexpr int16_t kSynthLabelNone = -1;        // nothing drawn
inline constexpr int16_t kSynthLabelBackground = -2;  // the cavity wall (not part of the twin)
inline constexpr int16_t kSynthLabelInstrument = -3;

enum class SynthView { kLeft, kRight };

struct SynthRenderOptions {
  // Standard deviation of the additive sensor noise (8-bit levels); 0 = none.
  double noise_sigma = 1.5;
  // Gaussian optical blur after distortion (px); softens aliasing at silhouettes. 0 = none.
  double blur_sigma = 0.6;
  // Scale of the specular highlights (0 = diffuse only, e.g. to test the texture alone).
  double specular = 1.0;
  bool Check() const {
    return noise_sigma >= 0 && noise_sigma < 50 && blur_sigma >= 0 && blur_sigma < 10 && specular >= 0 && specular <= 10;
  }
};

// One rendered view, all images of the camera's size (distorted like the camera when it has distortion).
struct SynthFrame {
  cv::Mat bgr;     // CV_8UC3
  cv::Mat labels;  // CV_16SC1: twin structure index, or kSynthLabelBackground / Instrument / None
  cv::Mat depth;   // CV_32FC1: z in the view's camera frame (mm), +inf where nothing is drawn
};

// Not thread-safe: use one renderer per thread (they may share the scene, which must outlive them).
class SynthRenderer {
 public:
  explicit SynthRenderer(const SynthScene& scene, const SynthRenderOptions& options = {});
  // Renders frame `index` (0 .. frames - 1) as seen by the left or (stereo scenes) the right camera.
  SynthFrame Render(int index, SynthView view = SynthView::kLeft);
  // The pinhole camera the rasterizer renders before distortion (the scene camera, with a margin when the
  // scene camera has distortion).
  const CameraModel& render_camera() const { return render_camera_; }

 private:
  void UpdateMovingMeshes(const SynthFrameState& state);
  void Shade(const SynthFrameState& state, const Rigid3& cam_from_left, cv::Mat* linear_rgb, cv::Mat* labels,
             cv::Mat* depth);

  const SynthScene& scene_;
  SynthRenderOptions options_;
  PatientTwin composite_;  // twin structures, then the cavity and the instrument placed in the twin frame
  int background_index_ = 0;
  int instrument_index_ = 0;
  std::vector<SynthMaterial> materials_;
  std::vector<std::vector<Eigen::Vector4f>> low_frequency_;  // per structure and rest vertex
  CameraModel render_camera_;
  cv::Mat map_x_, map_y_;  // distorted output pixel -> render pixel (when distorting)
  // Buffers reused from frame to frame.
  RasterImage raster_;
  cv::Mat linear_, warped_, noise_;
};

}  // namespace twinlabel
