#include "labelling/observed_contour.h"

#include <cmath>

namespace twinlabel {

std::string ObservedContourProblem(const ObservedContour& c, int width, int height) {
  if (c.structure.empty()) return "an observed contour needs a structure name";
  const size_t needed = c.closed ? 3 : 2;
  if (c.points_px.size() < needed)
    return std::string("an observed ") + (c.closed ? "closed contour" : "open polyline") + " needs at least " +
           std::to_string(needed) + " points (has " + std::to_string(c.points_px.size()) + ")";
  for (size_t i = 0; i < c.points_px.size(); ++i) {
    const Eigen::Vector2d& p = c.points_px[i];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
      return "point " + std::to_string(i) + " of the contour is NaN/inf";
    // Half a pixel around the image is still on it (pixel centres are at integers).
    const bool outside = p.x() < -0.5 || p.y() < -0.5 || (width > 0 && p.x() > width - 0.5) ||
                         (height > 0 && p.y() > height - 0.5);
    if (outside)
      return "point " + std::to_string(i) + " (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
             ") is outside the " + std::to_string(width) + "x" + std::to_string(height) + " image";
  }
  return {};
}

std::string PointsToText(const std::vector<Eigen::Vector2d>& points) {
  nlohmann::json a = nlohmann::json::array();
  for (const Eigen::Vector2d& p : points) a.push_back({p.x(), p.y()});
  return a.dump();
}

StatusOr<std::vector<Eigen::Vector2d>> PointsFromJson(const nlohmann::json& j) {
  if (!j.is_array()) return Status::Error("contour points must be a JSON array of [x, y] pairs");
  std::vector<Eigen::Vector2d> out;
  out.reserve(j.size());
  for (const nlohmann::json& p : j) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
      return Status::Error("contour point " + std::to_string(out.size()) + " is not an [x, y] pair of numbers");
    out.emplace_back(p[0].get<double>(), p[1].get<double>());
  }
  return out;
}

nlohmann::json ObservedContourToJson(const ObservedContour& c) {
  nlohmann::json points = nlohmann::json::array();
  for (const Eigen::Vector2d& p : c.points_px) points.push_back({p.x(), p.y()});
  return {{"id", c.id},           {"sequence_id", c.sequence_id}, {"frame", c.frame},
          {"structure", c.structure}, {"points", points},         {"closed", c.closed},
          {"author", c.author},   {"created_at", c.created_at}};
}

StatusOr<ObservedContour> ObservedContourFromJson(const nlohmann::json& j) {
  if (!j.is_object()) return Status::Error("an observed contour must be a JSON object");
  ObservedContour c;
  try {
    c.id = j.value("id", int64_t{0});
    c.sequence_id = j.value("sequence_id", int64_t{0});
    c.frame = j.at("frame").get<int64_t>();
    c.structure = j.at("structure").get<std::string>();
    c.closed = j.value("closed", true);
    c.author = j.value("author", std::string());
    c.created_at = j.value("created_at", std::string());
  } catch (const nlohmann::json::exception& e) {
    return Status::Error(std::string("observed contour: ") + e.what());
  }
  if (!j.contains("points")) return Status::Error("observed contour: no \"points\"");
  StatusOr<std::vector<Eigen::Vector2d>> points = PointsFromJson(j.at("points"));
  if (!points.ok()) return points.status();
  c.points_px = std::move(*points);
  return c;
}

}  // namespace twinlabel
