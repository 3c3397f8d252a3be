#include "assets/undistort_maps.h"

#include <atomic>
#include <map>
#include <mutex>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <Eigen/Core>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

namespace twinlabel {
namespace {

using Key = std::vector<double>;

// Small bounded caches; a key is every number the maps depend on.
template <typename V>
class Cache {
 public:
  std::shared_ptr<const V> Get(const Key& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    return it == entries_.end() ? nullptr : it->second;
  }
  std::shared_ptr<const V> Put(const Key& key, std::shared_ptr<const V> value) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto [it, inserted] = entries_.emplace(key, value);
    if (inserted) {
      order_.push_back(key);
      if (order_.size() > kCapacity) {
        entries_.erase(order_.front());
        order_.erase(order_.begin());
      }
    }
    return it->second;  // a concurrent Put of the same key keeps the first
  }
  void Clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.clear();
    order_.clear();
  }

 private:
  static constexpr size_t kCapacity = 16;
  std::mutex mutex_;
  std::map<Key, std::shared_ptr<const V>> entries_;
  std::vector<Key> order_;
};

Cache<RemapMaps>& MonoCache() {
  static Cache<RemapMaps> cache;
  return cache;
}

Cache<StereoRectification>& StereoCache() {
  static Cache<StereoRectification> cache;
  return cache;
}

std::atomic<int> maps_computed{0};

void AppendCamera(const CameraModel& cam, Key* key) {
  key->insert(key->end(), {static_cast<double>(cam.width), static_cast<double>(cam.height), cam.fx, cam.fy, cam.cx,
                           cam.cy, static_cast<double>(cam.num_dist)});
  key->insert(key->end(), cam.dist.begin(), cam.dist.end());
}

cv::Mat CvK(const CameraModel& cam) {
  return (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
}

cv::Mat CvDist(const CameraModel& cam) {
  cv::Mat d(1, cam.num_dist, CV_64F);
  for (int i = 0; i < cam.num_dist; ++i) d.at<double>(0, i) = cam.dist[i];
  return d;
}

std::shared_ptr<RemapMaps> ComputeMaps(const CameraModel& cam, const cv::Mat& R, const cv::Mat& P, cv::Size size) {
  auto maps = std::make_shared<RemapMaps>();
  cv::initUndistortRectifyMap(CvK(cam), CvDist(cam), R, P, size, CV_16SC2, maps->map1, maps->map2);
  maps->size = size;
  maps->output = cam.WithoutDistortion();
  maps->output.width = size.width;
  maps->output.height = size.height;
  maps->output.fx = P.at<double>(0, 0);
  maps->output.fy = P.at<double>(1, 1);
  maps->output.cx = P.at<double>(0, 2);
  maps->output.cy = P.at<double>(1, 2);
  maps_computed.fetch_add(1);
  return maps;
}

Status CheckImage(const cv::Mat& image, const CameraModel& cam, const char* which) {
  if (image.empty()) return Status::Error(std::string(which) + " image is empty");
  if (image.cols != cam.width || image.rows != cam.height)
    return Status::Error(std::string(which) + " image is " + std::to_string(image.cols) + "x" +
                         std::to_string(image.rows) + " but the calibration is for " + std::to_string(cam.width) +
                         "x" + std::to_string(cam.height));
  return Status::Ok();
}

}  // namespace

std::shared_ptr<const RemapMaps> UndistortMaps(const CameraModel& camera) {
  if (Status s = camera.Validate(); !s.ok()) throw std::invalid_argument("UndistortMaps: " + s.message());
  Key key;
  AppendCamera(camera, &key);
  if (auto hit = MonoCache().Get(key)) return hit;
  cv::Mat P = CvK(camera);
  return MonoCache().Put(key, ComputeMaps(camera, cv::Mat(), P, cv::Size(camera.width, camera.height)));
}

StatusOr<cv::Mat> UndistortImage(const cv::Mat& image, const CameraModel& camera) {
  if (Status s = camera.Validate(); !s.ok()) return s;
  if (Status s = CheckImage(image, camera, "the"); !s.ok()) return s;
  if (!camera.HasDistortion()) return image.clone();
  const auto maps = UndistortMaps(camera);
  cv::Mat out;
  cv::remap(image, out, maps->map1, maps->map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

StatusOr<std::shared_ptr<const StereoRectification>> StereoRectify(const Calibration& calibration,
                                                                   const StereoRectifyOptions& options) {
  if (!options.Check()) return Status::Error("invalid rectification options (alpha in [-1, 1], sizes >= 0)");
  if (!calibration.IsStereo()) return Status::Error("rectification needs a stereo calibration");
  const CameraModel& left = calibration.left;
  const CameraModel& right = *calibration.right;
  if (Status s = left.Validate(); !s.ok()) return s.WithContext("left camera");
  if (Status s = right.Validate(); !s.ok()) return s.WithContext("right camera");
  if (left.width != right.width || left.height != right.height)
    return Status::Error("the left and right cameras have different image sizes");
  const Rigid3& right_from_left = *calibration.right_from_left;
  if (right_from_left.translation.norm() <= 0) return Status::Error("the stereo baseline is zero");
  const cv::Size input(left.width, left.height);
  const cv::Size output(options.output_width > 0 ? options.output_width : left.width,
                        options.output_height > 0 ? options.output_height : left.height);

  Key key;
  AppendCamera(left, &key);
  AppendCamera(right, &key);
  const auto q = right_from_left.rotation.coeffs();
  key.insert(key.end(), {q.x(), q.y(), q.z(), q.w(), right_from_left.translation.x(), right_from_left.translation.y(),
                         right_from_left.translation.z(), options.alpha, options.zero_disparity ? 1.0 : 0.0,
                         static_cast<double>(output.width), static_cast<double>(output.height)});
  if (auto hit = StereoCache().Get(key)) return hit;

  auto rect = std::make_shared<StereoRectification>();
  cv::Mat R, T, Q;
  cv::eigen2cv(Eigen::Matrix3d(right_from_left.RotationMatrix()), R);
  cv::eigen2cv(Eigen::Vector3d(right_from_left.translation), T);
  try {
    cv::stereoRectify(CvK(left), CvDist(left), CvK(right), CvDist(right), input, R, T, rect->R1, rect->R2, rect->P1,
                      rect->P2, Q, options.zero_disparity ? cv::CALIB_ZERO_DISPARITY : 0, options.alpha, output,
                      &rect->valid_left, &rect->valid_right);
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("cv::stereoRectify failed: ") + e.err);
  }
  cv::cv2eigen(Q, rect->Q);
  rect->left = ComputeMaps(left, rect->R1, rect->P1, output);
  rect->right = ComputeMaps(right, rect->R2, rect->P2, output);
  rect->baseline_mm = right_from_left.translation.norm();
  return StereoCache().Put(key, rect);
}

StatusOr<std::pair<cv::Mat, cv::Mat>> RectifyPair(const cv::Mat& left, const cv::Mat& right,
                                                  const Calibration& calibration,
                                                  const StereoRectifyOptions& options) {
  auto rect = StereoRectify(calibration, options);
  if (!rect.ok()) return rect.status();
  if (Status s = CheckImage(left, calibration.left, "the left"); !s.ok()) return s;
  if (Status s = CheckImage(right, *calibration.right, "the right"); !s.ok()) return s;
  std::pair<cv::Mat, cv::Mat> out;
  cv::remap(left, out.first, (*rect)->left->map1, (*rect)->left->map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, out.second, (*rect)->right->map1, (*rect)->right->map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

int RemapMapsComputed() { return maps_computed.load(); }

void ClearRemapCache() {
  MonoCache().Clear();
  StereoCache().Clear();
}

}  // namespace twinlabel
