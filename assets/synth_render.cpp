#include "assets/synth_render.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/rasterizer.h"

namespace twinlabel {
namespace {

SynthMaterial MaterialOf(const TwinStructure& s) {
  switch (s.role) {
    case StructureRole::kParenchyma: return SynthMaterial::kParenchyma;
    case StructureRole::kTumour: return SynthMaterial::kTumour;
    case StructureRole::kArtery: return SynthMaterial::kArtery;
    case StructureRole::kVein: return SynthMaterial::kVein;
    case StructureRole::kUrinaryTract: return SynthMaterial::kUreter;
    case StructureRole::kOther: return SynthMaterial::kParenchyma;
  }
  return SynthMaterial::kParenchyma;
}

uint64_t NoiseSeed(uint32_t seed, int index, SynthView view) {
  uint64_t h = 0x9E3779B97F4A7C15ull ^ (static_cast<uint64_t>(seed) << 32) ^ static_cast<uint64_t>(index);
  h ^= view == SynthView::kRight ? 0xD1B54A32D192ED03ull : 0;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  return h | 1;  // cv::RNG treats 0 specially
}

// Display value (0-1) of a linear radiance: gamma 2 with a soft shoulder above 0.85.
inline float ToDisplayExact(float linear) {
  const float y = std::sqrt(std::max(linear, 0.f));
  return y < 0.85f ? y : 0.85f + 0.15f * (1.f - std::exp(-(y - 0.85f) / 0.15f));
}

// ToDisplayExact scaled to 8-bit levels, tabulated over [0, kMaxLinear] (about 0.01 levels apart).
class DisplayTable {
 public:
  static constexpr float kMaxLinear = 4.f;
  static constexpr int kSize = 1 << 15;
  DisplayTable() {
    for (int i = 0; i <= kSize; ++i) table_[i] = 255.f * ToDisplayExact(kMaxLinear * i / kSize);
  }
  float operator()(float linear) const {
    if (!(linear > 0.f)) return 0.f;
    if (linear >= kMaxLinear) return 255.f * ToDisplayExact(linear);
    const float u = linear * (kSize / kMaxLinear);
    const int i = static_cast<int>(u);
    return table_[i] + (u - i) * (table_[i + 1] - table_[i]);
  }

 private:
  float table_[kSize + 1];
};

const DisplayTable& Display() {
  static const DisplayTable table;
  return table;
}

struct Placement {
  Eigen::Matrix3f R;
  Eigen::Vector3f t;
};

Placement ToPlacement(const Rigid3& T) { return {T.RotationMatrix().cast<float>(), T.translation.cast<float>()}; }

}  // namespace

SynthRenderer::SynthRenderer(const SynthScene& scene, const SynthRenderOptions& options)
    : scene_(scene), options_(options) {
  if (!options.Check()) throw std::invalid_argument("SynthRenderOptions out of range");
  composite_ = scene.kidney.twin;
  for (const auto& s : composite_.structures) materials_.push_back(MaterialOf(s));
  TwinStructure cavity;
  cavity.name = "cavity";
  cavity.mesh = scene.background;
  background_index_ = static_cast<int>(composite_.structures.size());
  composite_.structures.push_back(cavity);
  materials_.push_back(SynthMaterial::kFat);
  TwinStructure instrument;
  instrument.name = "instrument";
  instrument.mesh = scene.instrument;
  instrument_index_ = static_cast<int>(composite_.structures.size());
  composite_.structures.push_back(instrument);
  materials_.push_back(SynthMaterial::kInstrument);

  // Low-frequency texture at the rest vertices, interpolated per pixel.
  for (size_t s = 0; s < composite_.structures.size(); ++s) {
    const TriangleMesh& rest = static_cast<int>(s) == background_index_   ? scene.background
                               : static_cast<int>(s) == instrument_index_ ? scene.instrument
                                                                          : scene.kidney.twin.structures[s].mesh;
    std::vector<Eigen::Vector4f> low(rest.positions.size());
    for (size_t v = 0; v < low.size(); ++v) low[v] = MaterialLowFrequency(materials_[s], rest.positions[v], scene.texture_seed);
    low_frequency_.push_back(std::move(low));
  }

  const CameraModel& cam = scene.camera;
  render_camera_ = cam.WithoutDistortion();
  if (cam.HasDistortion()) {
    // Pinhole canvas large enough for every ray of the distorted image, then the remap tables.
    double min_x = 0, min_y = 0, max_x = cam.width - 1, max_y = cam.height - 1;
    auto visit = [&](double u, double v) {
      const Eigen::Vector2d p = cam.UndistortPixel({u, v});
      min_x = std::min(min_x, p.x());
      max_x = std::max(max_x, p.x());
      min_y = std::min(min_y, p.y());
      max_y = std::max(max_y, p.y());
    };
    for (int u = 0; u < cam.width; u += 2) visit(u, 0), visit(u, cam.height - 1);
    for (int v = 0; v < cam.height; v += 2) visit(0, v), visit(cam.width - 1, v);
    const int mx = static_cast<int>(std::ceil(std::max(-min_x, max_x - (cam.width - 1)))) + 3;
    const int my = static_cast<int>(std::ceil(std::max(-min_y, max_y - (cam.height - 1)))) + 3;
    render_camera_.width = cam.width + 2 * mx;
    render_camera_.height = cam.height + 2 * my;
    render_camera_.cx = cam.cx + mx;
    render_camera_.cy = cam.cy + my;
    map_x_.create(cam.height, cam.width, CV_32FC1);
    map_y_.create(cam.height, cam.width, CV_32FC1);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const Eigen::Vector2d p = cam.UndistortPixel({static_cast<double>(u), static_cast<double>(v)});
        map_x_.at<float>(v, u) = static_cast<float>(p.x() + mx);
        map_y_.at<float>(v, u) = static_cast<float>(p.y() + my);
      }
  }
}

void SynthRenderer::UpdateMovingMeshes(const SynthFrameState& state) {
  const Placement twin_from_world = ToPlacement(state.world_from_twin.Inverse());
  const auto& bg_rest = scene_.background.positions;
  auto& bg = composite_.structures[background_index_].mesh.positions;
  for (size_t i = 0; i < bg.size(); ++i) bg[i] = twin_from_world.R * bg_rest[i] + twin_from_world.t;
  TwinStructure& instrument = composite_.structures[instrument_index_];
  instrument.visible = state.instrument_visible;
  if (state.instrument_visible) {
    const Placement twin_from_instrument = ToPlacement(state.cam_from_twin.Inverse() * state.cam_from_instrument);
    const auto& rest = scene_.instrument.positions;
    for (size_t i = 0; i < rest.size(); ++i)
      instrument.mesh.positions[i] = twin_from_instrument.R * rest[i] + twin_from_instrument.t;
  }
}

void SynthRenderer::Shade(const SynthFrameState& state, const Rigid3& cam_from_left, cv::Mat* linear_rgb,
                          cv::Mat* labels, cv::Mat* depth) {
  const CameraModel& cam = render_camera_;
  const Rigid3 cam_from_twin = cam_from_left * state.cam_from_twin;
  RasterOptions raster_options;
  RasterizeInto(cam, cam_from_twin, composite_, raster_options, &raster_);
  const RasterImage& raster = raster_;

  const int num_twin = static_cast<int>(scene_.kidney.twin.structures.size());
  // Rest meshes and their placement in this camera, per composite structure.
  std::vector<const TriangleMesh*> rest(composite_.structures.size());
  std::vector<Placement> cam_from_rest(composite_.structures.size());
  for (int s = 0; s < num_twin; ++s) {
    rest[s] = &scene_.kidney.twin.structures[s].mesh;
    cam_from_rest[s] = ToPlacement(cam_from_twin);
  }
  rest[background_index_] = &scene_.background;
  cam_from_rest[background_index_] = ToPlacement(cam_from_left * state.cam_from_world);
  rest[instrument_index_] = &scene_.instrument;
  cam_from_rest[instrument_index_] = ToPlacement(cam_from_left * state.cam_from_instrument);

  linear_rgb->create(cam.height, cam.width, CV_32FC3);
  labels->create(cam.height, cam.width, CV_16SC1);
  depth->create(cam.height, cam.width, CV_32FC1);
  const Eigen::Vector3f light = state.light_gain * state.light_rgb;
  const float inv_f2 = static_cast<float>(1.0 / (cam.fx * cam.fy));
  const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
  const float specular_scale = static_cast<float>(options_.specular);
  constexpr float kReferenceDistance = 200.f;  // mm at which the light's distance fall-off is 1
  for (int y = 0; y < cam.height; ++y) {
    cv::Vec3f* out = linear_rgb->ptr<cv::Vec3f>(y);
    int16_t* lab = labels->ptr<int16_t>(y);
    float* dep = depth->ptr<float>(y);
    for (int x = 0; x < cam.width; ++x) {
      const size_t i = static_cast<size_t>(y) * cam.width + x;
      const int s = raster.structure_id[i];
      dep[x] = raster.depth[i];
      if (s < 0) {
        lab[x] = kSynthLabelNone;
        out[x] = cv::Vec3f(0, 0, 0);
        continue;
      }
      lab[x] = s < num_twin ? static_cast<int16_t>(s)
                            : (s == background_index_ ? kSynthLabelBackground : kSynthLabelInstrument);
      const TriangleMesh& mesh = *rest[s];
      const auto& f = mesh.faces[raster.face_id[i]];
      const float b1 = raster.bary[i].x(), b2 = raster.bary[i].y(), b0 = 1.f - b1 - b2;
      const Eigen::Vector3f p_rest = b0 * mesh.positions[f[0]] + b1 * mesh.positions[f[1]] + b2 * mesh.positions[f[2]];
      const Eigen::Vector3f n_rest = b0 * mesh.normals[f[0]] + b1 * mesh.normals[f[1]] + b2 * mesh.normals[f[2]];
      const Placement& T = cam_from_rest[s];
      const Eigen::Vector3f p_cam = T.R * p_rest + T.t;
      const float distance = p_cam.norm();
      const Eigen::Vector3f n_cam = (T.R * n_rest).normalized();
      const float ndl = std::min(1.f, std::abs(n_cam.dot(p_cam)) / std::max(distance, 1e-6f));
      const auto& low = low_frequency_[s];
      const Eigen::Vector4f low_p = b0 * low[f[0]] + b1 * low[f[1]] + b2 * low[f[2]];
      const SynthAlbedo albedo = MaterialAlbedo(materials_[s], p_rest, low_p, scene_.texture_seed);
      const Eigen::Vector3f linear_albedo = albedo.rgb.cwiseProduct(albedo.rgb);
      const float spec = specular_scale * albedo.specular * std::pow(ndl, albedo.shininess);
      const float falloff = std::min(2.5f, (kReferenceDistance * kReferenceDistance) / (distance * distance));
      const float r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) * inv_f2;
      const float vignette = 1.f / ((1.f + 1.4f * r2) * (1.f + 1.4f * r2));
      const Eigen::Vector3f radiance =
          (falloff * vignette) * light.cwiseProduct(linear_albedo * (0.06f + 0.94f * ndl) + Eigen::Vector3f::Constant(spec));
      out[x] = cv::Vec3f(radiance.z(), radiance.y(), radiance.x());  // BGR
    }
  }
}

SynthFrame SynthRenderer::Render(int index, SynthView view) {
  if (index < 0 || index >= static_cast<int>(scene_.frames.size()))
    throw std::out_of_range("SynthRenderer::Render: frame index out of range");
  if (view == SynthView::kRight && !scene_.IsStereo())
    throw std::invalid_argument("SynthRenderer::Render: the scene has no right camera");
  const SynthFrameState& state = scene_.frames[index];
  const Rigid3 cam_from_left = view == SynthView::kRight ? *scene_.right_from_left : Rigid3::Identity();
  UpdateMovingMeshes(state);
  cv::Mat labels, depth;
  Shade(state, cam_from_left, &linear_, &labels, &depth);

  SynthFrame frame;
  cv::Mat* linear = &linear_;
  if (!map_x_.empty()) {
    cv::remap(linear_, warped_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    linear = &warped_;
    cv::remap(labels, frame.labels, map_x_, map_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
              cv::Scalar(kSynthLabelNone));
    cv::remap(depth, frame.depth, map_x_, map_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
              cv::Scalar(std::numeric_limits<float>::infinity()));
  } else {
    frame.labels = labels;
    frame.depth = depth;
  }
  if (options_.blur_sigma > 0) cv::GaussianBlur(*linear, *linear, cv::Size(0, 0), options_.blur_sigma);

  noise_.create(linear->size(), CV_32FC3);
  if (options_.noise_sigma > 0) {
    cv::RNG rng(NoiseSeed(scene_.options.seed, index, view));
    rng.fill(noise_, cv::RNG::NORMAL, 0.0, options_.noise_sigma);
  } else {
    noise_.setTo(cv::Scalar::all(0));
  }
  frame.bgr.create(linear->size(), CV_8UC3);
  const DisplayTable& display = Display();
  for (int y = 0; y < linear->rows; ++y) {
    const cv::Vec3f* in = linear->ptr<cv::Vec3f>(y);
    const cv::Vec3f* nz = noise_.ptr<cv::Vec3f>(y);
    cv::Vec3b* out = frame.bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < linear->cols; ++x)
      for (int c = 0; c < 3; ++c)
        out[x][c] = cv::saturate_cast<uint8_t>(display(in[x][c]) + nz[x][c]);
  }
  return frame;
}

}  // namespace twinlabel
