#include "tracking/silhouette_edges.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace twinlabel {
namespace {
// A contour sample: its twin point and the outward image normal at its pixel.
struct ContourPoint {
  Eigen::Vector3d p_in_twin;
  Eigen::Vector2d normal;
};

float Bilinear(const cv::Mat& m, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return 0.f;
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

// Outer-contour samples of the silhouette at the view's pose, lifted to the twin, with outward normals.
std::vector<ContourPoint> SampleContour(SilhouetteEdgeView& edge_view, int samples) {
  const TwinView& view = *edge_view.twin_view;
  cv::Mat& mask = edge_view.mask;
  cv::Rect nonzero;
  view.FeatureMaskInto(&mask, &nonzero);
  std::vector<std::vector<cv::Point>> contours;
  if (nonzero.empty()) return {};
  // (OpenCV 4 leaves the mask as it is; the offset gives whole-image coordinates.)
  cv::findContours(mask(nonzero), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, nonzero.tl());
  size_t total = 0;
  for (const auto& c : contours) total += c.size();
  std::vector<ContourPoint> out;
  if (total == 0) return out;
  // The normals come from the gradient of the blurred mask, needed only near the contour: blurred in the contours'
  // bounding box widened by a margin (the blur of a sub-image reads the pixels around it, so the values there are
  // those of the whole image), differentiated there (a contour pixel is at least the margin minus one away from a
  // box edge that is not the image's own).
  cv::Rect box = cv::boundingRect(contours[0]);
  for (size_t i = 1; i < contours.size(); ++i) box |= cv::boundingRect(contours[i]);
  constexpr int kMargin = 4;
  box = cv::Rect(box.x - kMargin, box.y - kMargin, box.width + 2 * kMargin, box.height + 2 * kMargin) &
        cv::Rect(0, 0, mask.cols, mask.rows);
  cv::Mat &soft = edge_view.soft, &blurred = edge_view.blurred, &gx = edge_view.mask_gx, &gy = edge_view.mask_gy;
  // The blur (sigma 2: a 17-tap kernel) reads 8 px around the box: converted there only.
  constexpr int kBlurReach = 8;
  const cv::Rect read = cv::Rect(box.x - kBlurReach, box.y - kBlurReach, box.width + 2 * kBlurReach,
                                 box.height + 2 * kBlurReach) & cv::Rect(0, 0, mask.cols, mask.rows);
  mask(read).convertTo(soft, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(soft(box - read.tl()), blurred, cv::Size(0, 0), 2.0);
  cv::Sobel(blurred, gx, CV_32F, 1, 0, 3);
  cv::Sobel(blurred, gy, CV_32F, 0, 1, 3);
  const double step = std::max(1.0, static_cast<double>(total) / samples);
  double next = 0;
  size_t k = 0;
  for (const auto& c : contours)
    for (const cv::Point& q : c) {
      if (static_cast<double>(k++) < next) continue;
      next += step;
      // Skip the image border: the silhouette is cut there, not an edge of the organ.
      if (q.x < 2 || q.y < 2 || q.x >= mask.cols - 2 || q.y >= mask.rows - 2) continue;
      const cv::Point in_box(q.x - box.x, q.y - box.y);
      const Eigen::Vector2d n(-gx.at<float>(in_box), -gy.at<float>(in_box));  // inside -> outside
      if (n.norm() < 1e-6) continue;
      const auto lifted = view.Lift(cv::Point2f(static_cast<float>(q.x), static_cast<float>(q.y)));
      if (!lifted) continue;
      out.push_back({*lifted, n.normalized()});
    }
  return out;
}

// Edge candidates along one normal: the step contrast (mean inside minus mean outside over `window` px each side)
// at each offset in [-range, range], where the image gradient there points along the normal.
struct EdgeSearch {
  double best_positive = std::nan(""), best_negative = std::nan("");  // offsets (px)
  double positive_score = 0, negative_score = 0;
};

EdgeSearch SearchEdge(const cv::Mat& grey, const cv::Mat& gx, const cv::Mat& gy, const Eigen::Vector2d& pixel,
                      const Eigen::Vector2d& normal, double range, int window, const ContourSnapOptions& o) {
  const int steps = static_cast<int>(std::ceil(range));
  const int n = 2 * (steps + window) + 1;
  std::vector<double> profile(static_cast<size_t>(n)), prefix(static_cast<size_t>(n) + 1, 0.0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x = pixel + (i - steps - window) * normal;
    profile[static_cast<size_t>(i)] = Bilinear(grey, x.x(), x.y());
    prefix[static_cast<size_t>(i) + 1] = prefix[static_cast<size_t>(i)] + profile[static_cast<size_t>(i)];
  }
  EdgeSearch out;
  std::vector<double> contrast(static_cast<size_t>(2 * steps + 1), 0.0);
  for (int k = -steps; k <= steps; ++k) {
    const int c = k + steps + window;  // profile index of offset k
    const double inside = (prefix[static_cast<size_t>(c)] - prefix[static_cast<size_t>(c - window)]) / window;
    const double outside = (prefix[static_cast<size_t>(c + window + 1)] - prefix[static_cast<size_t>(c + 1)]) / window;
    contrast[static_cast<size_t>(k + steps)] = inside - outside;
  }
  auto refine = [&](int k) {  // parabola through the neighbouring |contrast|
    double offset = k;
    if (k > -steps && k < steps) {
      const double a = std::abs(contrast[static_cast<size_t>(k + steps - 1)]),
                   b = std::abs(contrast[static_cast<size_t>(k + steps)]),
                   c = std::abs(contrast[static_cast<size_t>(k + steps + 1)]);
      const double denom = a - 2 * b + c;
      if (denom < 0) offset += std::clamp(0.5 * (a - c) / denom, -0.5, 0.5);
    }
    return offset;
  };
  int best_pos = 0, best_neg = 0;
  for (int k = -steps; k <= steps; ++k) {
    const double v = contrast[static_cast<size_t>(k + steps)];
    if (std::abs(v) < o.min_gradient) continue;
    const Eigen::Vector2d x = pixel + k * normal;
    const Eigen::Vector2d g(Bilinear(gx, x.x(), x.y()), Bilinear(gy, x.x(), x.y()));
    if (std::abs(g.dot(normal)) < o.min_direction_cos * g.norm() || g.norm() < 1e-6) continue;
    if (v > out.positive_score) out.positive_score = v, best_pos = k, out.best_positive = 0;
    if (-v > out.negative_score) out.negative_score = -v, best_neg = k, out.best_negative = 0;
  }
  if (std::isfinite(out.best_positive)) out.best_positive = refine(best_pos);
  if (std::isfinite(out.best_negative)) out.best_negative = refine(best_neg);
  return out;
}
}  // namespace

Status PrepareSilhouetteEdgeView(const cv::Mat& image, const CameraModel& camera, const Rigid3& view_from_ref,
                                 const PatientTwin& twin, const ContourSnapOptions& options, const char* which,
                                 SilhouetteEdgeView* view) {
  if (Status s = camera.Validate(); !s.ok()) return s.WithContext(which);
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return Status::Error(std::string(which) + ": contour snap needs an 8-bit grey or BGR image");
  if (image.cols != camera.width || image.rows != camera.height)
    return Status::Error(std::string(which) + ": the image is " + std::to_string(image.cols) + "x" +
                         std::to_string(image.rows) + " but the camera is " + std::to_string(camera.width) + "x" +
                         std::to_string(camera.height));
  view->camera = camera;
  view->view_from_ref = view_from_ref;
  if (image.channels() == 3) cv::cvtColor(image, view->grey, cv::COLOR_BGR2GRAY);
  else view->grey = image;
  view->grey.convertTo(view->grey, CV_32F);
  if (options.gradient_sigma_px > 0)
    cv::GaussianBlur(view->grey, view->grey, cv::Size(0, 0), options.gradient_sigma_px);
  cv::Sobel(view->grey, view->gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(view->grey, view->gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  TwinViewOptions view_options;
  view_options.raster_scale = 1.0;
  view_options.erode_px = 0;
  view_options.structures = options.structures;
  view->twin_view = std::make_unique<TwinView>(camera, twin, view_options);
  // Rendered every round of every snap at full resolution: skip back faces when that changes no pixel.
  (void)view->twin_view->EnableBackfaceCulling();
  view->twin_view->SkipExactResolve();
  return Status::Ok();
}

int FindSilhouetteEdgeMatches(std::vector<SilhouetteEdgeView>& views, const Rigid3& pose, double range,
                              const ContourSnapOptions& options, std::vector<SilhouetteEdgeMatch>* matches) {
  matches->clear();
  int sampled = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    SilhouetteEdgeView& view = views[v];
    const Rigid3 view_from_twin = view.view_from_ref * pose;
    view.twin_view->Render(view_from_twin);
    const std::vector<ContourPoint> contour = SampleContour(view, options.samples);
    sampled += static_cast<int>(contour.size());
    // The twin is brighter or darker than its surround along most of its rim: the polarity with the larger
    // total contrast is kept for the view and round, so texture edges of the other sign are not taken.
    std::vector<EdgeSearch> found(contour.size());
    std::vector<Eigen::Vector2d> pixels(contour.size());
    double positive = 0, negative = 0;
    for (size_t i = 0; i < contour.size(); ++i) {
      pixels[i] = view.camera.Project(view_from_twin * contour[i].p_in_twin);
      if (!pixels[i].allFinite()) continue;
      found[i] = SearchEdge(view.grey, view.gx, view.gy, pixels[i], contour[i].normal, range,
                            options.contrast_window_px, options);
      positive += found[i].positive_score;
      negative += found[i].negative_score;
    }
    for (size_t i = 0; i < contour.size(); ++i) {
      const double offset = positive >= negative ? found[i].best_positive : found[i].best_negative;
      if (!pixels[i].allFinite() || !std::isfinite(offset)) continue;
      // The edge should lie on the silhouette's boundary, rim_offset_px outward of the sample.
      matches->push_back({v, contour[i].p_in_twin, contour[i].normal,
                          pixels[i] + (offset - options.rim_offset_px) * contour[i].normal});
    }
  }
  return sampled;
}

double EdgeHuber(double e, double k) {
  const double a = std::abs(e);
  return a <= k ? 0.5 * e * e : k * (a - 0.5 * k);
}

bool SilhouetteEdgeResidual(const SilhouetteEdgeView& view, const Rigid3& pose, const SilhouetteEdgeMatch& m,
                            double* residual, Eigen::Matrix<double, 1, 6>* jacobian) {
  const Eigen::Vector3d q = pose * m.p_in_twin;       // reference camera
  const Eigen::Vector3d p = view.view_from_ref * q;   // this view's camera
  if (!(p.z() > 1e-6)) return false;
  const Eigen::Vector2d u = view.camera.Project(p);
  if (!u.allFinite()) return false;
  *residual = m.normal.dot(u - m.target);
  if (jacobian) {
    // d(pixel)/d(p) for the pinhole part; d(q)/d(rho, omega) = [I, -[q]x] for a left perturbation of the
    // reference pose, and d(p)/d(q) = R_view_from_ref.
    Eigen::Matrix<double, 2, 3> dpi;
    dpi << view.camera.fx / p.z(), 0, -view.camera.fx * p.x() / (p.z() * p.z()), 0, view.camera.fy / p.z(),
        -view.camera.fy * p.y() / (p.z() * p.z());
    Eigen::Matrix<double, 3, 6> dq;
    dq.leftCols<3>().setIdentity();
    dq(0, 3) = 0, dq(0, 4) = q.z(), dq(0, 5) = -q.y();
    dq(1, 3) = -q.z(), dq(1, 4) = 0, dq(1, 5) = q.x();
    dq(2, 3) = q.y(), dq(2, 4) = -q.x(), dq(2, 5) = 0;
    *jacobian = m.normal.transpose() * dpi * view.view_from_ref.RotationMatrix() * dq;
  }
  return true;
}

double SilhouetteEdgeMisfit(std::vector<SilhouetteEdgeView>& views, const Rigid3& pose, double range,
                            const ContourSnapOptions& options) {
  std::vector<SilhouetteEdgeMatch> matches;
  const int sampled = FindSilhouetteEdgeMatches(views, pose, range, options, &matches);
  if (sampled == 0) return std::numeric_limits<double>::infinity();
  double cost = static_cast<double>(sampled - static_cast<int>(matches.size())) * EdgeHuber(range, options.huber_px);
  for (const SilhouetteEdgeMatch& m : matches) {
    const Eigen::Vector2d u = views[m.view].camera.Project(views[m.view].view_from_ref * (pose * m.p_in_twin));
    cost += EdgeHuber(m.normal.dot(u - m.target), options.huber_px);
  }
  return cost / sampled;
}

StatusOr<double> SilhouetteEdgeMisfitAt(const cv::Mat& image, const CameraModel& camera, const PatientTwin& twin,
                                        const Rigid3& cam_from_twin, double range, const ContourSnapOptions& options) {
  if (!options.Check()) return Status::Error("invalid contour snap options");
  std::vector<SilhouetteEdgeView> views(1);
  if (Status s = PrepareSilhouetteEdgeView(image, camera, Rigid3::Identity(), twin, options, "image", &views[0]);
      !s.ok())
    return s;
  return SilhouetteEdgeMisfit(views, cam_from_twin, range, options);
}

}  // namespace twinlabel
