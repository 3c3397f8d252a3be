#include "tracking/contour_registration.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "tracking/silhouette_edges.h"

namespace twinlabel {
namespace {

// The nearest point of a polyline to p, with the polyline's unit normal there and whether it is an open end.
struct Nearest {
  double distance = std::numeric_limits<double>::infinity();
  Eigen::Vector2d point;
  Eigen::Vector2d normal;
  bool at_open_end = false;
};

Nearest NearestOnPolyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& line, bool closed) {
  Nearest best;
  const size_t n = line.size();
  const size_t segments = closed ? n : n - 1;
  for (size_t i = 0; i < segments; ++i) {
    const Eigen::Vector2d a = line[i], b = line[(i + 1) % n];
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    if (len2 <= 0) continue;
    const double s = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
    const Eigen::Vector2d q = a + s * ab;
    const double d = (p - q).norm();
    if (d < best.distance) {
      best.distance = d;
      best.point = q;
      best.normal = Eigen::Vector2d(-ab.y(), ab.x()).normalized();
      best.at_open_end = !closed && ((i == 0 && s <= 0.0) || (i + 1 == segments && s >= 1.0));
    }
  }
  return best;
}

Nearest NearestOnOutline(const Eigen::Vector2d& p, const std::vector<OutlinePolyline>& outline) {
  Nearest best;
  for (const OutlinePolyline& l : outline) {
    const Nearest n = NearestOnPolyline(p, l.points, true);
    if (n.distance < best.distance) best = n;
  }
  return best;
}

struct Prepared {
  int structure;
  std::vector<Eigen::Vector2d> observed_pinhole;  // undistorted pixels
  bool closed;
};

double MeanError(const CameraModel& camera, const PatientTwin& twin, const Rigid3& pose,
                 const std::vector<StructureContour>& contours, const ContourMetricsOptions& o) {
  double sum = 0;
  int n = 0;
  for (const StructureContour& c : contours) {
    auto e = ContourAlignmentError(camera, twin, c.structure, pose, c.points_px, c.closed, o);
    if (!e.ok()) continue;
    sum += e->mean_px;
    ++n;
  }
  return n ? sum / n : std::numeric_limits<double>::infinity();
}

}  // namespace

StatusOr<ContourRegistrationResult> RegisterToContours(const CameraModel& camera, const PatientTwin& twin,
                                                       const Rigid3& init_cam_from_twin,
                                                       const std::vector<StructureContour>& contours,
                                                       const ContourRegistrationOptions& options) {
  return RegisterToContours(camera, twin, init_cam_from_twin, contours, options, cv::Mat());
}

StatusOr<ContourRegistrationResult> RegisterToContours(const CameraModel& camera, const PatientTwin& twin,
                                                       const Rigid3& init_cam_from_twin,
                                                       const std::vector<StructureContour>& contours,
                                                       const ContourRegistrationOptions& options,
                                                       const cv::Mat& image) {
  if (!options.Check()) return Status::Error("invalid contour registration options");
  if (contours.empty()) return Status::Error("no observed contour to register to");
  if (!init_cam_from_twin.IsValid()) return Status::Error("the initial pose has NaN/inf values");
  std::vector<Prepared> prepared;
  for (const StructureContour& c : contours) {
    const int index = twin.FindName(c.structure);
    if (index < 0) return Status::Error("unknown structure '" + c.structure + "'");
    if (c.points_px.size() < (c.closed ? 3u : 2u))
      return Status::Error("the observed contour of '" + c.structure + "' has too few points");
    Prepared p{index, {}, c.closed};
    for (const Eigen::Vector2d& q : c.points_px) {
      const Eigen::Vector2d u = camera.HasDistortion() ? camera.UndistortPixel(q) : q;
      if (u.allFinite()) p.observed_pinhole.push_back(u);
    }
    prepared.push_back(std::move(p));
  }
  const CameraModel pinhole = camera.WithoutDistortion();
  const bool use_edges = options.edge_weight > 0;
  std::vector<SilhouetteEdgeView> edge_views;
  if (use_edges) {
    if (image.empty()) return Status::Error("the silhouette-to-edge term needs the frame's image");
    edge_views.resize(1);
    if (Status s = PrepareSilhouetteEdgeView(image, camera, Rigid3::Identity(), twin, options.edges, "image",
                                             &edge_views[0]);
        !s.ok())
      return s;
  }
  std::vector<SilhouetteEdgeMatch> edge_matches;
  ContourRegistrationResult result;
  result.cam_from_twin = init_cam_from_twin;
  result.mean_px_before = MeanError(camera, twin, init_cam_from_twin, contours, options.outline);
  Rigid3 pose = init_cam_from_twin;
  // Levenberg-Marquardt: a round whose pose has a higher mean robust cost than the last accepted one is undone
  // (back to that pose and its normal equations, with ten times the damping); an accepted one lowers the damping
  // again. Open (partly hidden) contours leave directions weakly constrained, where undamped Gauss-Newton steps
  // could run off by metres.
  Rigid3 accepted_pose = pose;
  double accepted_cost = std::numeric_limits<double>::infinity();
  Eigen::Matrix<double, 6, 6> accepted_H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> accepted_g = Eigen::Matrix<double, 6, 1>::Zero();
  double damping = options.damping;
  for (int round = 0; round < options.rounds; ++round) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    double cost = 0, cost_weight = 0;  // robust cost of this round's pose, and the weights it is the mean over
    int used = 0;
    for (const Prepared& p : prepared) {
      // The outline in the pinhole image (its raw pixels undistorted again).
      StatusOr<std::vector<OutlinePolyline>> outline =
          ProjectStructureOutline(camera, twin, p.structure, pose, options.outline);
      if (!outline.ok()) return outline.status();
      for (OutlinePolyline& l : *outline)
        for (Eigen::Vector2d& q : l.points)
          if (camera.HasDistortion()) q = camera.UndistortPixel(q);
      // Pixels near the outline, so that only the vertices projecting there are measured exactly.
      cv::Mat near_outline(pinhole.height, pinhole.width, CV_8U, cv::Scalar(0));
      const int thickness = 2 * static_cast<int>(std::ceil(options.rim_px)) + 3;
      for (const OutlinePolyline& l : *outline) {
        std::vector<cv::Point> line;
        for (const Eigen::Vector2d& q : l.points)
          if (q.allFinite()) line.emplace_back(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
        if (line.size() >= 2) cv::polylines(near_outline, line, true, cv::Scalar(255), thickness);
      }
      for (const Eigen::Vector3f& v : twin.structures[static_cast<size_t>(p.structure)].mesh.positions) {
        const Eigen::Vector3d x = pose * v.cast<double>();
        if (x.z() <= 1.0) continue;
        const Eigen::Vector2d u = pinhole.ProjectPinhole(x);
        const int px = static_cast<int>(std::lround(u.x())), py = static_cast<int>(std::lround(u.y()));
        if (px < 0 || py < 0 || px >= near_outline.cols || py >= near_outline.rows || !near_outline.at<uint8_t>(py, px))
          continue;
        const Nearest own = NearestOnOutline(u, *outline);
        if (own.distance > options.rim_px) continue;
        // The vertex stands for the outline point next to it (a vertex up to rim_px inside the outline would
        // otherwise pull the silhouette too wide); its motion gives the Jacobian.
        const Nearest near = NearestOnPolyline(own.point, p.observed_pinhole, p.closed);
        if (near.at_open_end || near.distance > options.max_distance_px) continue;
        const double r = near.normal.dot(own.point - near.point);
        // d(u)/d(x) for the pinhole, and d(x)/d(xi) = [I | -[x]x] for a left perturbation.
        Eigen::Matrix<double, 2, 3> du;
        du << pinhole.fx / x.z(), 0, -pinhole.fx * x.x() / (x.z() * x.z()), 0, pinhole.fy / x.z(),
            -pinhole.fy * x.y() / (x.z() * x.z());
        Eigen::Matrix<double, 3, 6> dx;
        dx.leftCols<3>().setIdentity();
        dx.rightCols<3>() << 0, x.z(), -x.y(), -x.z(), 0, x.x(), x.y(), -x.x(), 0;
        const Eigen::Matrix<double, 1, 6> J = near.normal.transpose() * du * dx;
        const double w = std::abs(r) <= options.huber_px ? 1.0 : options.huber_px / std::abs(r);
        H += w * J.transpose() * J;
        g += w * J.transpose() * r;
        cost += EdgeHuber(r, options.huber_px);
        cost_weight += 1;
        ++used;
      }
    }
    result.points = used;
    if (use_edges) {
      // The silhouette against the image edges at this round's search range, in the same normal equations.
      const std::vector<double>& ranges = options.edges.search_px;
      const double range = ranges[std::min<size_t>(static_cast<size_t>(round), ranges.size() - 1)];
      result.edge_sampled = FindSilhouetteEdgeMatches(edge_views, pose, range, options.edges, &edge_matches);
      if (result.edge_sampled == 0)
        return Status::Error("the twin's silhouette is not in the image (silhouette-to-edge term)");
      result.edge_matched = static_cast<int>(edge_matches.size());
      for (const SilhouetteEdgeMatch& m : edge_matches) {
        double r = 0;
        Eigen::Matrix<double, 1, 6> J;
        if (!SilhouetteEdgeResidual(edge_views[m.view], pose, m, &r, &J)) continue;
        const double k = options.edges.huber_px;
        const double w = options.edge_weight * (std::abs(r) <= k ? 1.0 : k / std::abs(r));
        H += w * J.transpose() * J;
        g += w * J.transpose() * r;
        cost += options.edge_weight * EdgeHuber(r, k);
        cost_weight += options.edge_weight;
      }
    }
    if (used < 6) {
      if (round == 0) return Status::Error("no point of the projected outlines lies near the observed contours");
      break;
    }
    const double mean_cost = cost_weight > 0 ? cost / cost_weight : std::numeric_limits<double>::infinity();
    if (mean_cost <= accepted_cost) {
      accepted_pose = pose;
      accepted_cost = mean_cost;
      accepted_H = H;
      accepted_g = g;
      damping = std::max(options.damping, damping / 3);
    } else {
      damping = std::min(damping * 10, 1e8);
    }
    Eigen::Matrix<double, 6, 6> A = accepted_H;
    A.diagonal() += damping * accepted_H.diagonal();
    const Eigen::Matrix<double, 6, 1> step = -A.ldlt().solve(accepted_g);
    if (!step.allFinite()) break;
    pose = Rigid3::Exp(step) * accepted_pose;
    result.rounds = round + 1;
    if (step.head<3>().norm() < options.min_translation_step && step.tail<3>().norm() < options.min_rotation_step) {
      result.converged = true;
      break;
    }
  }
  // Converged: the last step was too small to matter; otherwise the last step was never measured, and the pose
  // with the lowest cost is the one accepted last.
  if (!result.converged) pose = accepted_pose;
  result.cam_from_twin = pose;
  result.mean_px = MeanError(camera, twin, pose, contours, options.outline);
  if (use_edges) {
    double sum = 0;
    int n = 0;
    for (const SilhouetteEdgeMatch& m : edge_matches) {
      double r = 0;
      if (!SilhouetteEdgeResidual(edge_views[m.view], pose, m, &r, nullptr)) continue;
      sum += r * r;
      ++n;
    }
    result.edge_rms_px = n ? std::sqrt(sum / n) : 0.0;
  }
  return result;
}

}  // namespace twinlabel
