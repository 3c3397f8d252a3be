#include "assets/synth_scene.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <stdexcept>

#include "assets/synth_geometry.h"
#include "assets/synth_texture.h"

namespace twinlabel {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Camera motion of a preset: sinusoids with amplitudes (rad, mm) and periods (s); phases come from the seed.
struct MotionParams {
  double azimuth_amp = 25 * kDeg, azimuth_period = 10;
  double elevation_amp = 15 * kDeg, elevation_period = 13;
  double roll_amp = 8 * kDeg, roll_period = 17;
  double depth_mean = 200, depth_amp = 50, depth_period = 8;
  double target_amp = 8, target_period = 11;
  double tremor_amp = 0;  // rad, 6-9 Hz hand tremor
};

MotionParams PresetMotion(SynthPreset preset) {
  MotionParams m;
  if (preset == SynthPreset::kFast) {
    m.azimuth_amp = 35 * kDeg;
    m.azimuth_period = 3.0;
    m.elevation_amp = 20 * kDeg;
    m.elevation_period = 3.7;
    m.roll_amp = 15 * kDeg;
    m.roll_period = 4.3;
    m.depth_period = 2.2;
    m.target_amp = 12;
    m.target_period = 2.7;
    m.tremor_amp = 0.6 * kDeg;
  }
  return m;
}

class Phases {
 public:
  explicit Phases(uint32_t seed) : rng_(seed * 747796405u + 2891336453u) {}
  double Next() { return 2.0 * M_PI * static_cast<double>(rng_() >> 8) / 16777216.0; }

 private:
  std::mt19937 rng_;
};

// cam_from_world for a camera at `eye` looking at `target`, image y roughly along world +y, then rolled.
Rigid3 LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_R_cam;
  world_R_cam << x, y, z;
  const Eigen::Matrix3d rolled = world_R_cam * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return Rigid3(rolled, eye).Inverse();
}

// A bumpy ellipsoidal cavity (normals pointing out of the cavity) enclosing organ and camera paths.
TriangleMesh MakeCavity(uint32_t seed) {
  TriangleMesh mesh = MakeIcosphere(4);
  const Eigen::Vector3f centre(0.f, 0.f, -170.f);
  const Eigen::Vector3f radii(320.f, 320.f, 240.f);
  WarpVertices(&mesh, [&](const Eigen::Vector3f& u) {
    const float bump = 1.f + 0.035f * FractalNoise(2.5f * u, 3, seed + 901);
    return Eigen::Vector3f(centre + bump * radii.cwiseProduct(u));
  });
  mesh.ComputeVertexNormals();
  return mesh;
}

Rigid3 Breathing(double t, double phase) {
  // Asymmetric respiratory cycle: fast inhale, slow exhale; 4 s period.
  const double c = 0.5 - 0.5 * std::cos(2 * M_PI * t / 4.0 + phase);
  const double s = std::pow(c, 1.5);
  const Eigen::Vector3d direction = Eigen::Vector3d(0.9, 0.2, 0.35).normalized();
  const Eigen::AngleAxisd rotation(2.0 * kDeg * s, Eigen::Vector3d(0.1, 1.0, 0.2).normalized());
  return Rigid3(rotation.toRotationMatrix(), 5.0 * s * direction);
}

double Smooth01(double x) {
  const double t = std::clamp(x, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

const char* PresetName(SynthPreset preset) {
  switch (preset) {
    case SynthPreset::kSmooth: return "smooth";
    case SynthPreset::kFast: return "fast";
    case SynthPreset::kOcclusion: return "occlusion";
    case SynthPreset::kStereo: return "stereo";
    case SynthPreset::kDegraded: return "degraded";
  }
  return "smooth";
}

StatusOr<SynthPreset> PresetFromName(const std::string& name) {
  for (SynthPreset p : {SynthPreset::kSmooth, SynthPreset::kFast, SynthPreset::kOcclusion, SynthPreset::kStereo,
                        SynthPreset::kDegraded})
    if (name == PresetName(p)) return p;
  return Status::Error("unknown preset '" + name + "' (use smooth, fast, occlusion, stereo or degraded)");
}

std::string SynthSceneOptions::Problem() const {
  if (num_frames < 1 || num_frames > 1000000) return "frame count must be between 1 and 1000000";
  if (width < 64 || height < 64 || width > 4096 || height > 4096) return "size must be between 64 and 4096 pixels";
  if (width % 2 != 0 || height % 2 != 0) return "width and height must be even (H.264 yuv420p)";
  if (!(fps > 0) || fps > 1000) return "fps must be positive (at most 1000)";
  if (!(baseline_mm > 0) || baseline_mm > 100) return "stereo baseline must be between 0 and 100 mm";
  if (const std::string why = degrade.Problem(); !why.empty()) return "degradations: " + why;
  return "";
}

SynthScene MakeSynthScene(const SynthSceneOptions& requested) {
  if (const std::string why = requested.Problem(); !why.empty())
    throw std::invalid_argument("SynthSceneOptions: " + why);
  SynthSceneOptions options = requested;
  if (options.preset == SynthPreset::kDegraded) {
    options.degrade.enabled |= kAllSynthDegradations;
    options.distortion = true;
  }
  SynthScene scene;
  scene.options = options;
  // The schedule's own seed stream: the scene's motion, anatomy and texture do not depend on the degradations.
  scene.schedule = MakeDegradeSchedule(options.degrade, options.num_frames, options.fps,
                                       options.seed * 2654435761u + 0x6C8E9CF5u, options.width);
  SynthKidneyOptions kidney_options;
  kidney_options.seed = options.seed;
  scene.kidney = MakeSynthKidney(kidney_options);
  scene.texture_seed = options.seed * 2246822519u + 3266489917u;
  scene.background = MakeCavity(scene.texture_seed);
  scene.instrument = MakeCylinderX(5.0, 220.0, 24, 22);
  scene.instrument.ComputeVertexNormals();

  // Endoscope-like intrinsics: about 61 degrees horizontal field of view, principal point slightly off-centre.
  CameraModel& cam = scene.camera;
  cam.width = options.width;
  cam.height = options.height;
  cam.fx = 0.85 * options.width;
  cam.fy = cam.fx;
  cam.cx = 0.5 * options.width - 0.5 + 0.005 * options.width;
  cam.cy = 0.5 * options.height - 0.5 - 0.004 * options.height;
  // Five coefficients even when all are zero: calibration files then always carry a 1x5 distortion vector.
  cam.num_dist = 5;
  if (options.distortion) cam.dist = {-0.28, 0.09, 0.0005, -0.0004, 0.0, 0, 0, 0};
  if (options.preset == SynthPreset::kStereo) {
    scene.right_camera = cam;
    scene.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-options.baseline_mm, 0, 0));
  }

  const MotionParams m = PresetMotion(options.preset);
  Phases phases(options.seed);
  const double ph_az = phases.Next(), ph_el = phases.Next(), ph_roll = phases.Next(), ph_depth = phases.Next();
  const double ph_tx = phases.Next(), ph_ty = phases.Next(), ph_breath = phases.Next();
  const double ph_tremor1 = phases.Next(), ph_tremor2 = phases.Next(), ph_inst = phases.Next();
  const bool occlusion = options.preset == SynthPreset::kOcclusion;
  const int n = options.num_frames;
  scene.frames.resize(n);
  for (int i = 0; i < n; ++i) {
    SynthFrameState& f = scene.frames[i];
    const double t = i / options.fps;
    f.time_s = t;
    const double az = m.azimuth_amp * std::sin(2 * M_PI * t / m.azimuth_period + ph_az) +
                      m.tremor_amp * std::sin(2 * M_PI * 7.3 * t + ph_tremor1);
    const double el = m.elevation_amp * std::sin(2 * M_PI * t / m.elevation_period + ph_el) +
                      m.tremor_amp * std::sin(2 * M_PI * 8.9 * t + ph_tremor2);
    const double roll = m.roll_amp * std::sin(2 * M_PI * t / m.roll_period + ph_roll);
    const double depth = m.depth_mean + m.depth_amp * std::sin(2 * M_PI * t / m.depth_period + ph_depth);
    const Eigen::Vector3d target(m.target_amp * std::sin(2 * M_PI * t / m.target_period + ph_tx),
                                 0.6 * m.target_amp * std::sin(2 * M_PI * t / (1.3 * m.target_period) + ph_ty), 0.0);
    // The camera looks at the anterior face (-z) from a direction tilted by azimuth (about y) and elevation.
    const Eigen::Vector3d view_dir =
        (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(el, Eigen::Vector3d::UnitX()) *
         Eigen::Vector3d(0, 0, 1));
    f.cam_from_world = LookAt(target - depth * view_dir, target, roll);
    f.world_from_twin = options.breathing ? Breathing(t, ph_breath) : Rigid3::Identity();
    f.cam_from_twin = f.cam_from_world * f.world_from_twin;

    if (occlusion) {
      // The instrument sweeps right to left across the organ during the middle half of the sequence, in front
      // of it; the light dims and warms during the last part.
      const double u = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
      const double sweep = (u - 0.2) / 0.55;
      const double z_tip = 0.6 * (f.cam_from_twin * Eigen::Vector3d::Zero()).z();
      const double half_w = z_tip * 0.5 * cam.width / cam.fx;
      const double half_h = z_tip * 0.5 * cam.height / cam.fy;
      const Eigen::Vector3d tip(half_w * (1.25 - 1.9 * sweep),
                                half_h * (0.15 + 0.15 * std::sin(2 * M_PI * 1.1 * t + ph_inst)), z_tip);
      const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 0.45, -0.35).normalized();
      const Eigen::Vector3d side = axis.cross(Eigen::Vector3d::UnitZ()).normalized();
      Eigen::Matrix3d R;
      R << axis, side, axis.cross(side);
      f.cam_from_instrument = Rigid3(R, tip);
      f.instrument_visible = sweep > -0.05 && sweep < 1.05;
      const double dim = Smooth01((u - 0.55) / 0.15) * (1.0 - Smooth01((u - 0.85) / 0.1));
      f.light_gain = static_cast<float>(1.0 - 0.4 * dim);
      f.light_rgb = Eigen::Vector3f(1.f, static_cast<float>(1.0 - 0.08 * dim), static_cast<float>(1.0 - 0.18 * dim));
    }
    // Leave-view excursion: the camera turns away about an axis in its image plane and back; the instrument
    // stays where it is in the world.
    const SynthFrameDegrade& d = scene.schedule.frames[i];
    if (d.pan_rad != 0) {
      const Eigen::Vector3d axis(d.pan_axis.x(), d.pan_axis.y(), 0.0);
      const Rigid3 turned_from_cam(Eigen::AngleAxisd(d.pan_rad, axis.normalized()).toRotationMatrix(),
                                   Eigen::Vector3d::Zero());
      f.cam_from_world = turned_from_cam * f.cam_from_world;
      f.cam_from_twin = f.cam_from_world * f.world_from_twin;
      f.cam_from_instrument = turned_from_cam * f.cam_from_instrument;
    }
  }
  return scene;
}

Calibration SynthScene::MakeCalibration() const {
  Calibration calib;
  calib.left = camera;
  if (IsStereo()) {
    calib.right = *right_camera;
    calib.right_from_left = *right_from_left;
    // Rectified pair (identical K, pure x baseline): OpenCV's disparity-to-depth matrix with Tx = -baseline.
    const double tx = right_from_left->translation.x();
    Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
    Q(0, 0) = 1;
    Q(0, 3) = -camera.cx;
    Q(1, 1) = 1;
    Q(1, 3) = -camera.cy;
    Q(2, 3) = camera.fx;
    Q(3, 2) = -1.0 / tx;
    Q(3, 3) = (camera.cx - right_camera->cx) / tx;
    calib.Q = Q;
  }
  return calib;
}

PoseTrack SynthScene::GroundTruth() const {
  PoseTrack track;
  track.camera = camera;
  track.fps = options.fps;
  track.frames.reserve(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    PoseTrackFrame f;
    f.index = static_cast<int64_t>(i);
    const SynthFrameDegrade* d = i < schedule.frames.size() ? &schedule.frames[i] : nullptr;
    f.cam_from_twin = frames[d != nullptr ? d->shown_frame : i].cam_from_twin;
    f.extra["source"] = "synthetic";
    if (d != nullptr && d->duplicate) f.extra["duplicate_of"] = static_cast<int64_t>(i) - 1;
    track.frames.push_back(std::move(f));
  }
  return track;
}

}  // namespace twinlabel
