#include "core/rasterizer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "core/raster_scan.h"

namespace twinlabel {
namespace {

using raster_internal::ScanTarget;
using raster_internal::ScanTriangle;
using raster_internal::ScreenVertex;

constexpr float kInf = std::numeric_limits<float>::infinity();

// Camera-frame vertices of one structure, kept for the per-pixel resolve.
struct StructureGeometry {
  std::vector<Eigen::Vector3d> p_in_cam;
  std::vector<ScreenVertex> screen;  // w = 0 marks a vertex nearer than the near plane
};

std::vector<int> StructuresToDraw(const PatientTwin& twin, const RasterOptions& options) {
  std::vector<int> list;
  if (options.structures.empty()) {
    for (size_t i = 0; i < twin.structures.size(); ++i)
      if (twin.structures[i].visible) list.push_back(static_cast<int>(i));
  } else {
    list = options.structures;
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    for (int s : list) {
      if (s < 0 || s >= static_cast<int>(twin.structures.size()))
        throw std::out_of_range("RasterOptions::structures has index " + std::to_string(s) + " but the twin has " +
                                std::to_string(twin.structures.size()) + " structures");
    }
  }
  if (twin.structures.size() > static_cast<size_t>(std::numeric_limits<int16_t>::max()))
    throw std::out_of_range("the rasterizer supports at most 32767 structures");
  return list;
}

void CheckInputs(const CameraModel& camera, const RasterOptions& options) {
  if (Status s = camera.Validate(); !s.ok()) throw std::invalid_argument("Rasterize: invalid camera: " + s.message());
  if (!options.Check()) throw std::invalid_argument("Rasterize: invalid RasterOptions (near_mm > 0, ambient in [0,1])");
}

ScreenVertex ProjectVertex(const CameraModel& camera, const Eigen::Vector3d& p) {
  // The same expression as CameraModel::ProjectPinhole, so coverage tests can use it bit for bit.
  return {camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy, 1.0 / p.z()};
}

// The point where segment a-b meets the plane z = near, computed from the endpoints in a canonical order so
// that the two faces sharing the edge get the same point.
Eigen::Vector3d ClipToNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double near) {
  const bool forward = std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  const Eigen::Vector3d& p = forward ? a : b;
  const Eigen::Vector3d& q = forward ? b : a;
  const double t = (near - p.z()) / (q.z() - p.z());
  Eigen::Vector3d x = p + t * (q - p);
  x.z() = near;
  return x;
}

// Draws the structures into the target: transform once per vertex, cull, clip, scan. Fills geometry for
// every drawn structure (indexed by structure) and accumulates stats.
void RasterPass(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                const std::vector<int>& list, const RasterOptions& options, ScanTarget* target,
                std::vector<StructureGeometry>* geometry, RasterStats* stats) {
  const Eigen::Matrix3d R = cam_from_twin.RotationMatrix();
  const Eigen::Vector3d t = cam_from_twin.translation;
  const double near = options.near_mm;
  geometry->resize(twin.structures.size());
  for (int s : list) {
    const TriangleMesh& mesh = twin.structures[s].mesh;
    StructureGeometry& g = (*geometry)[s];
    const size_t n = mesh.positions.size();
    g.p_in_cam.resize(n);
    g.screen.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = R * mesh.positions[i].cast<double>() + t;
      g.p_in_cam[i] = p;
      g.screen[i] = p.z() >= near ? ProjectVertex(camera, p) : ScreenVertex{0, 0, 0};
    }
    const int16_t sid = static_cast<int16_t>(s);
    stats->faces += mesh.faces.size();
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const auto& face = mesh.faces[f];
      if (face[0] >= n || face[1] >= n || face[2] >= n)
        throw std::out_of_range("structure '" + twin.structures[s].name + "' face " + std::to_string(f) +
                                " has a vertex index out of range");
      const Eigen::Vector3d& p0 = g.p_in_cam[face[0]];
      const Eigen::Vector3d& p1 = g.p_in_cam[face[1]];
      const Eigen::Vector3d& p2 = g.p_in_cam[face[2]];
      if (options.cull_backfaces) {
        // Counter-clockwise from outside: front faces have their normal towards the camera centre.
        if ((p1 - p0).cross(p2 - p0).dot(p0) >= 0) {
          ++stats->faces_culled;
          continue;
        }
      }
      const ScreenVertex& s0 = g.screen[face[0]];
      const ScreenVertex& s1 = g.screen[face[1]];
      const ScreenVertex& s2 = g.screen[face[2]];
      const int num_in = (s0.w > 0) + (s1.w > 0) + (s2.w > 0);
      const int32_t fid = static_cast<int32_t>(f);
      if (num_in == 3) {
        stats->pixels_written += ScanTriangle(s0, s1, s2, sid, fid, target);
        continue;
      }
      if (num_in == 0) {
        ++stats->faces_behind;
        continue;
      }
      ++stats->faces_clipped;
      // Sutherland-Hodgman against z = near: 3 or 4 vertices, fanned from the first.
      const Eigen::Vector3d* p[3] = {&p0, &p1, &p2};
      const ScreenVertex* sv[3] = {&s0, &s1, &s2};
      ScreenVertex poly[4];
      int m = 0;
      for (int k = 0; k < 3; ++k) {
        const int l = (k + 1) % 3;
        const bool in_k = sv[k]->w > 0, in_l = sv[l]->w > 0;
        if (in_k) poly[m++] = *sv[k];
        if (in_k != in_l) poly[m++] = ProjectVertex(camera, ClipToNear(*p[k], *p[l], near));
      }
      stats->pixels_written += ScanTriangle(poly[0], poly[1], poly[2], sid, fid, target);
      if (m == 4) stats->pixels_written += ScanTriangle(poly[0], poly[2], poly[3], sid, fid, target);
    }
  }
}

template <typename Vec>
Vec Interpolate3(const std::vector<Vec>& values, const std::array<uint32_t, 3>& face, double b1, double b2) {
  const float w1 = static_cast<float>(b1), w2 = static_cast<float>(b2), w0 = 1.0f - w1 - w2;
  return w0 * values[face[0]] + w1 * values[face[1]] + w2 * values[face[2]];
}

uint8_t ToByte(float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

// Lambert colour of a covered pixel (headlight: the light comes along the viewing ray d).
void ShadePixel(const PatientTwin& twin, int s, const std::array<uint32_t, 3>& face, const Eigen::Matrix3d& R,
                const Eigen::Vector3d& e1, const Eigen::Vector3d& e2, const Eigen::Vector3d& d, double b1, double b2,
                const RasterOptions& options, uint8_t* rgb) {
  const TwinStructure& structure = twin.structures[s];
  const TriangleMesh& mesh = structure.mesh;
  Eigen::Vector3d normal = e1.cross(e2);
  if (mesh.normals.size() == mesh.positions.size()) {
    const Eigen::Vector3f n = Interpolate3(mesh.normals, face, b1, b2);
    if (n.squaredNorm() > 0) normal = R * n.cast<double>();
  }
  const double cos_angle = std::abs(normal.normalized().dot(d.normalized()));
  Eigen::Vector3f base = structure.color;
  if (options.texture && mesh.uvs.size() == mesh.positions.size()) {
    base = options.texture(s, Interpolate3(mesh.uvs, face, b1, b2));
  } else if (mesh.colors.size() == mesh.positions.size()) {
    base = Interpolate3(mesh.colors, face, b1, b2);
  }
  const float shade = options.ambient + (1.0f - options.ambient) * static_cast<float>(cos_angle);
  rgb[0] = ToByte(base.x() * shade);
  rgb[1] = ToByte(base.y() * shade);
  rgb[2] = ToByte(base.z() * shade);
}

// Background value of every buffer in pixels [begin, end) of the image.
void FillBackground(RasterImage* image, size_t begin, size_t end) {
  if (begin >= end) return;
  std::fill(image->depth.begin() + begin, image->depth.begin() + end, kInf);
  // -1 is all one bits and 0.0f all zero bits: byte fills, which the C library does fastest.
  static_assert(sizeof(Eigen::Vector2f) == 2 * sizeof(float));
  std::memset(image->face_id.data() + begin, 0xff, (end - begin) * sizeof(int32_t));
  if (image->bary.empty()) return;  // not kept (RasterOptions::exact_resolve off)
  std::memset(static_cast<void*>(image->bary.data() + begin), 0, (end - begin) * sizeof(Eigen::Vector2f));
}

// Per covered pixel: exact depth and barycentrics from the ray through the pixel centre, then colour. Only the
// rectangle that was drawn into is visited pixel by pixel; the rest is filled in bulk.
void Resolve(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
             const std::vector<StructureGeometry>& geometry, const RasterOptions& options, const ScanTarget& drawn,
             RasterImage* image) {
  const Eigen::Matrix3d R = cam_from_twin.RotationMatrix();
  const size_t width = static_cast<size_t>(image->width), height = static_cast<size_t>(image->height);
  if (drawn.drawn_max_y < drawn.drawn_min_y) {
    FillBackground(image, 0, width * height);
    return;
  }
  const size_t x0 = static_cast<size_t>(drawn.drawn_min_x), x1 = static_cast<size_t>(drawn.drawn_max_x) + 1;
  const size_t y0 = static_cast<size_t>(drawn.drawn_min_y), y1 = static_cast<size_t>(drawn.drawn_max_y) + 1;
  FillBackground(image, 0, y0 * width + x0);
  for (size_t y = y0; y < y1; ++y) {
    if (y > y0) FillBackground(image, (y - 1) * width + x1, y * width + x0);
    const double ray_y = (static_cast<double>(y) - camera.cy) / camera.fy;
    for (size_t x = x0; x < x1; ++x) {
      const size_t i = y * width + x;
      const int s = image->structure_id[i];
      if (s < 0) {
        image->depth[i] = kInf;
        image->face_id[i] = -1;
        if (options.exact_resolve) image->bary[i].setZero();
        continue;
      }
      if (!options.exact_resolve) {  // ids and the scan's depth only
        image->depth[i] = 1.0f / image->depth[i];
        continue;
      }
      const auto& face = twin.structures[s].mesh.faces[image->face_id[i]];
      const StructureGeometry& g = geometry[s];
      const Eigen::Vector3d& p0 = g.p_in_cam[face[0]];
      const Eigen::Vector3d e1 = g.p_in_cam[face[1]] - p0, e2 = g.p_in_cam[face[2]] - p0;
      const Eigen::Vector3d d((static_cast<double>(x) - camera.cx) / camera.fx, ray_y, 1.0);
      // Moller-Trumbore: p0 + b1 e1 + b2 e2 = z d.
      const Eigen::Vector3d pvec = d.cross(e2);
      const double det = e1.dot(pvec);
      double b1 = 1.0 / 3.0, b2 = 1.0 / 3.0, z = 1.0 / image->depth[i];
      if (std::abs(det) > 1e-300 && std::isfinite(det)) {
        const Eigen::Vector3d tvec = -p0;
        const Eigen::Vector3d qvec = tvec.cross(e1);
        const double inv_det = 1.0 / det;
        b1 = tvec.dot(pvec) * inv_det;
        b2 = d.dot(qvec) * inv_det;
        z = e2.dot(qvec) * inv_det;
      }
      image->depth[i] = static_cast<float>(z);
      image->bary[i] = Eigen::Vector2f(static_cast<float>(b1), static_cast<float>(b2));
      if (options.want_color) ShadePixel(twin, s, face, R, e1, e2, d, b1, b2, options, &image->color_rgb[3 * i]);
    }
  }
  FillBackground(image, (y1 - 1) * width + x1, width * height);
}

// Per-thread vertex buffers reused from frame to frame: no allocation (and no page faults) per rendering.
std::vector<StructureGeometry>& Scratch() {
  thread_local std::vector<StructureGeometry> geometry;
  return geometry;
}

// Renders ids and inverse depth only (no resolve); used by RenderDepth and ComputeVisibility.
void RasterIds(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
               const std::vector<int>& list, const RasterOptions& options, std::vector<float>* inv_depth,
               std::vector<int16_t>* structure_id, std::vector<int32_t>* face_id) {
  const size_t num_pixels = static_cast<size_t>(camera.width) * camera.height;
  inv_depth->assign(num_pixels, 0.0f);
  ScanTarget target{camera.width, camera.height, inv_depth->data(), nullptr, nullptr};
  if (structure_id) {
    structure_id->assign(num_pixels, -1);
    face_id->assign(num_pixels, -1);
    target.structure_id = structure_id->data();
    target.face_id = face_id->data();
  }
  RasterStats stats;
  RasterPass(camera, cam_from_twin, twin, list, options, &target, &Scratch(), &stats);
}

}  // namespace

bool RasterOptions::Check() const {
  return std::isfinite(near_mm) && near_mm > 0 && ambient >= 0.0f && ambient <= 1.0f && (exact_resolve || !want_color);
}

size_t RasterImage::CountPixels(int structure) const {
  if (structure < 0) return static_cast<size_t>(std::count_if(structure_id.begin(), structure_id.end(),
                                                              [](int16_t s) { return s >= 0; }));
  return static_cast<size_t>(std::count(structure_id.begin(), structure_id.end(), static_cast<int16_t>(structure)));
}

std::vector<uint8_t> RasterImage::Mask(int structure) const {
  std::vector<uint8_t> mask(structure_id.size());
  for (size_t i = 0; i < structure_id.size(); ++i) {
    const bool on = structure < 0 ? structure_id[i] >= 0 : structure_id[i] == structure;
    mask[i] = on ? 255 : 0;
  }
  return mask;
}

void RasterizeInto(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                   const RasterOptions& options, RasterImage* image) {
  CheckInputs(camera, options);
  const std::vector<int> list = StructuresToDraw(twin, options);
  image->width = camera.width;
  image->height = camera.height;
  image->stats = RasterStats();
  const size_t num_pixels = static_cast<size_t>(camera.width) * camera.height;
  // The depth buffer holds w = 1/z while scanning and z after the resolve, which also fills face_id and bary
  // (so they need no clearing here). assign() keeps the capacity of a reused image.
  image->depth.assign(num_pixels, 0.0f);
  image->structure_id.assign(num_pixels, -1);
  image->face_id.resize(num_pixels);
  if (options.exact_resolve) {
    image->bary.resize(num_pixels);
  } else {
    image->bary.clear();
  }
  if (options.want_color) {
    image->color_rgb.assign(3 * num_pixels, 0);
  } else {
    image->color_rgb.clear();
  }
  ScanTarget target{camera.width, camera.height, image->depth.data(), image->structure_id.data(),
                    image->face_id.data()};
  std::vector<StructureGeometry>& geometry = Scratch();
  RasterPass(camera, cam_from_twin, twin, list, options, &target, &geometry, &image->stats);
  Resolve(camera, cam_from_twin, twin, geometry, options, target, image);
}

RasterImage Rasterize(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                      const RasterOptions& options) {
  RasterImage image;
  RasterizeInto(camera, cam_from_twin, twin, options, &image);
  return image;
}

void RenderDepthInto(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                     const RasterOptions& options, std::vector<float>* depth) {
  CheckInputs(camera, options);
  RasterIds(camera, cam_from_twin, twin, StructuresToDraw(twin, options), options, depth, nullptr, nullptr);
  for (float& v : *depth) v = v > 0 ? 1.0f / v : kInf;
}

std::vector<float> RenderDepth(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                               const RasterOptions& options) {
  std::vector<float> depth;
  RenderDepthInto(camera, cam_from_twin, twin, options, &depth);
  return depth;
}

StructureVisibility ComputeVisibility(const CameraModel& camera, const Rigid3& cam_from_twin, const PatientTwin& twin,
                                      int structure, const RasterOptions& options) {
  CheckInputs(camera, options);
  if (structure < 0 || structure >= static_cast<int>(twin.structures.size()))
    throw std::out_of_range("ComputeVisibility: no structure " + std::to_string(structure));
  std::vector<float> inv_depth;
  std::vector<int16_t> ids;
  std::vector<int32_t> faces;
  StructureVisibility result;
  RasterIds(camera, cam_from_twin, twin, StructuresToDraw(twin, options), options, &inv_depth, &ids, &faces);
  result.visible_pixels = static_cast<size_t>(std::count(ids.begin(), ids.end(), static_cast<int16_t>(structure)));
  RasterIds(camera, cam_from_twin, twin, {structure}, options, &inv_depth, &ids, &faces);
  result.unoccluded_pixels = static_cast<size_t>(std::count(ids.begin(), ids.end(), static_cast<int16_t>(structure)));
  result.fraction = result.unoccluded_pixels > 0
                        ? static_cast<double>(result.visible_pixels) / static_cast<double>(result.unoccluded_pixels)
                        : 0.0;
  return result;
}

std::optional<Eigen::Vector3d> LiftPixel(const RasterImage& image, const PatientTwin& twin, int x, int y) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height) return std::nullopt;
  const size_t i = static_cast<size_t>(y) * image.width + x;
  const int s = image.structure_id[i];
  if (s < 0) return std::nullopt;
  if (s >= static_cast<int>(twin.structures.size()))
    throw std::out_of_range("LiftPixel: the image refers to structure " + std::to_string(s) +
                            ", which this twin does not have");
  const TriangleMesh& mesh = twin.structures[s].mesh;
  const int32_t f = image.face_id[i];
  if (f < 0 || static_cast<size_t>(f) >= mesh.faces.size())
    throw std::out_of_range("LiftPixel: face id out of range for this twin");
  const auto& face = mesh.faces[f];
  const double b1 = image.bary[i].x(), b2 = image.bary[i].y(), b0 = 1.0 - b1 - b2;
  return b0 * mesh.positions[face[0]].cast<double>() + b1 * mesh.positions[face[1]].cast<double>() +
         b2 * mesh.positions[face[2]].cast<double>();
}

}  // namespace twinlabel
