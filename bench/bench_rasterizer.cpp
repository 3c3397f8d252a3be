// CPU rasterizer throughput on one core: a 50k-triangle closed ellipsoid at 640x512, against a reference
// measured in the same run: OpenCV cv::fillConvexPoly of every projected triangle into a mask (no depth test,
// no ids, no barycentrics). Usage: bench_rasterizer [rounds=15]
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/mesh_primitives.h"
#include "core/rasterizer.h"

namespace {

using namespace twinlabel;
using Clock = std::chrono::steady_clock;

std::vector<Rigid3> MakePoses(int count) {
  std::vector<Rigid3> poses;
  for (int i = 0; i < count; ++i) {
    const double a = 2.0 * M_PI * i / count;
    const Eigen::Vector3d axis = Eigen::Vector3d(std::cos(a), std::sin(a), 0.5).normalized();
    poses.emplace_back(Eigen::Quaterniond(Eigen::AngleAxisd(a, axis)),
                       Eigen::Vector3d(10 * std::cos(3 * a), 8 * std::sin(2 * a), 190 + 20 * std::sin(a)));
  }
  return poses;
}

// The reference: project every vertex, fill every triangle (both sides, no depth test) with 8 sub-pixel bits.
size_t FillPolyReference(const CameraModel& cam, const Rigid3& pose, const TriangleMesh& mesh, cv::Mat* mask) {
  mask->setTo(0);
  const Eigen::Matrix3d R = pose.RotationMatrix();
  std::vector<cv::Point> px(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3d p = R * mesh.positions[i].cast<double>() + pose.translation;
    px[i] = cv::Point(static_cast<int>(std::lround((cam.fx * p.x() / p.z() + cam.cx) * 256.0)),
                      static_cast<int>(std::lround((cam.fy * p.y() / p.z() + cam.cy) * 256.0)));
  }
  for (const auto& f : mesh.faces) {
    const cv::Point tri[3] = {px[f[0]], px[f[1]], px[f[2]]};
    cv::fillConvexPoly(*mask, tri, 3, cv::Scalar(255), cv::LINE_8, 8);
  }
  return static_cast<size_t>(cv::countNonZero(*mask));
}

// CPU time of this thread (ms): unlike wall time it does not count the time the shared machine gives to others.
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(3, std::atoi(argv[1])) : 15;
  cv::setNumThreads(1);
  PatientTwin twin;
  TwinStructure kidney;
  kidney.name = "ellipsoid";
  kidney.role = StructureRole::kParenchyma;
  kidney.mesh = MakeEllipsoid(Eigen::Vector3d(55, 35, 28), 50);
  twin.structures.push_back(kidney);
  CameraModel cam;
  cam.width = 640;
  cam.height = 512;
  cam.fx = cam.fy = 620;
  cam.cx = 319.5;
  cam.cy = 255.5;
  const std::vector<Rigid3> poses = MakePoses(16);
  std::printf("bench_rasterizer: %zu triangles, %zu vertices, %dx%d, %zu poses x %d rounds, one thread\n",
              twin.NumFaces(), twin.NumVertices(), cam.width, cam.height, poses.size(), rounds);

  struct Method {
    const char* name;
    RasterOptions options;
    bool depth_only = false;
    bool fresh_image = false;  // a new RasterImage per frame instead of RasterizeInto a reused one
    std::vector<double> ms, cpu_ms;
  };
  std::vector<Method> methods(5);
  methods[0].name = "RasterizeInto (ids, depth, bary; both sides)";
  methods[1].name = "Rasterize, new image each frame";
  methods[1].fresh_image = true;
  methods[2].name = "RasterizeInto (cull_backfaces)";
  methods[2].options.cull_backfaces = true;
  methods[3].name = "RasterizeInto (want_color, shaded)";
  methods[3].options.want_color = true;
  methods[4].name = "RenderDepthInto (depth only)";
  methods[4].depth_only = true;
  std::vector<double> reference_ms, reference_cpu_ms;
  RasterImage reused;
  std::vector<float> depth;
  cv::Mat mask(cam.height, cam.width, CV_8U);

  // Coverage agreement with the reference (both fill pixel centres inside the projected triangles).
  size_t ours_pixels = 0, ref_pixels = 0, both_pixels = 0;
  for (const Rigid3& pose : poses) {
    const RasterImage image = Rasterize(cam, pose, twin);
    ref_pixels += FillPolyReference(cam, pose, twin.structures[0].mesh, &mask);
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const bool a = image.Covered(x, y), b = mask.at<uint8_t>(y, x) != 0;
        ours_pixels += a;
        both_pixels += a && b;
      }
    }
  }
  const double iou = static_cast<double>(both_pixels) / static_cast<double>(ours_pixels + ref_pixels - both_pixels);
  std::printf("coverage: %.1f%% of the image on average, IoU with the fillConvexPoly mask %.4f\n",
              100.0 * ours_pixels / (poses.size() * cam.width * cam.height), iou);

  size_t sink = 0;
  for (int r = 0; r < rounds; ++r) {
    // Interleave methods within each round so that load changes on the shared machine hit them alike.
    auto t0 = Clock::now();
    double c0 = ThreadCpuMs();
    for (const Rigid3& pose : poses) sink += FillPolyReference(cam, pose, twin.structures[0].mesh, &mask);
    reference_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / poses.size());
    reference_cpu_ms.push_back((ThreadCpuMs() - c0) / poses.size());
    for (Method& m : methods) {
      t0 = Clock::now();
      c0 = ThreadCpuMs();
      for (const Rigid3& pose : poses) {
        if (m.depth_only) {
          RenderDepthInto(cam, pose, twin, m.options, &depth);
          sink += depth.size();
        } else if (m.fresh_image) {
          sink += Rasterize(cam, pose, twin, m.options).stats.pixels_written;
        } else {
          RasterizeInto(cam, pose, twin, m.options, &reused);
          sink += reused.stats.pixels_written;
        }
      }
      m.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / poses.size());
      m.cpu_ms.push_back((ThreadCpuMs() - c0) / poses.size());
    }
  }
  // Medians over rounds; wall time, and the thread's CPU time (what one core gives on an unloaded machine).
  const double ref = Median(reference_ms), ref_cpu = Median(reference_cpu_ms);
  std::printf("%-46s %9s %9s %9s %9s %s\n", "method", "wall ms", "wall fps", "cpu ms", "cpu fps", "ratio vs ref");
  std::printf("%-46s %9.3f %9.1f %9.3f %9.1f %s\n", "cv::fillConvexPoly mask (reference, no depth)", ref,
              1000.0 / ref, ref_cpu, 1000.0 / ref_cpu, "1.00");
  for (const Method& m : methods) {
    const double ms = Median(m.ms), cpu = Median(m.cpu_ms);
    std::printf("%-46s %9.3f %9.1f %9.3f %9.1f %.2f (cpu %.2f)\n", m.name, ms, 1000.0 / ms, cpu, 1000.0 / cpu,
                ms / ref, cpu / ref_cpu);
  }
  const double wall_fps = 1000.0 / Median(methods[0].ms), cpu_fps = 1000.0 / Median(methods[0].cpu_ms);
  std::printf("goal >= 100 fps on one core (RasterizeInto, default options): %s (%.1f fps of CPU time, %.1f fps wall)\n",
              cpu_fps >= 100 ? "MET" : "NOT MET", cpu_fps, wall_fps);
  std::printf("(checksum %zu)\n", sink);
  return 0;
}
