// Damaged and hostile input files (issue 12): a truncated mp4, meshes with inf/NaN vertices, glTF URIs that
// climb out of their folder, counts and image sizes far beyond the bytes behind them. Each must give a clear
// error (or, for video, the frames that are really there) and never crash or allocate what the file cannot hold.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "assets/calibration_io.h"
#include "assets/mesh_io.h"
#include "assets/pose_track.h"
#include "assets/video_source.h"
#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

// A fresh folder named after the test and the process.
class HostileInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("twinlabel_hostile_" + std::string(info->name()) + "_" +
                                        std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  }

  fs::path dir_;
};

long PeakRssKiB() {
  rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

std::string Floats(const std::vector<float>& values) {
  std::string bytes(values.size() * 4, '\0');
  std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

// A one-triangle glTF whose POSITION accessor (VEC3 float, `count` elements) reads buffer `uri`.
std::string TriangleGltf(const std::string& uri, uint64_t count = 3, uint64_t byte_length = 36) {
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
 "buffers": [{"uri": ")" + uri + R"(", "byteLength": )" + std::to_string(byte_length) + R"(}],
 "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": )" + std::to_string(byte_length) + R"(}],
 "accessors": [{"bufferView": 0, "componentType": 5126, "count": )" + std::to_string(count) +
         R"(, "type": "VEC3"}]})";
}

const std::vector<float> kTriangle = {0, 0, 0, 10, 0, 0, 0, 10, 0};

// What a cut copy of an ffmpeg-made mp4 gives, frame by frame, against the complete file.
struct CutResult {
  bool opened = false;
  std::string open_error;
  int64_t listed = 0;          // frame_count of the cut file
  int64_t damage_noted = 0;    // info().damage is set
  int64_t matching = 0;        // frames equal to the complete file's frame of the same number
  int64_t failed = 0;          // frames refused with a message
  int64_t wrong = 0;           // frames served with other pixels than the complete file's frame of that number
  int64_t first_bad = -1;      // first frame that failed or was wrong
  bool next_refused = false;   // Frame(listed) fails with a message
};

class TruncatedMp4 : public HostileInputs {
 protected:
  // Makes the complete file once per layout ("faststart": moov first; "moov_at_end": ffmpeg's default).
  std::string MakeFull(const std::string& layout) {
    const std::string full = (dir_ / (layout + ".mp4")).string();
    const std::string flags = std::string("-c:v libx264 -preset ultrafast -g 12 -bf 2 -pix_fmt yuv420p") +
                              (layout == "faststart" ? " -movflags +faststart" : "");
    EXPECT_TRUE(testing::MakeVideo("testsrc2=size=160x120:rate=25:duration=4", flags, full));
    return full;
  }

  CutResult Cut(const std::string& full, VideoSource& whole, int percent) {
    CutResult r;
    const std::string cut = (dir_ / (fs::path(full).stem().string() + "_" + std::to_string(percent) + ".mp4"))
                                .string();
    fs::copy_file(full, cut, fs::copy_options::overwrite_existing);
    fs::resize_file(cut, fs::file_size(full) * percent / 100);
    VideoOpenOptions options;
    options.use_index_cache = false;
    auto source = VideoSource::Open(cut, options);
    if (!source.ok()) {
      r.open_error = source.status().message();
      return r;
    }
    r.opened = true;
    r.listed = (*source)->info().frame_count;
    r.damage_noted = !(*source)->info().damage.empty();
    for (int64_t i = 0; i < r.listed; ++i) {
      auto frame = (*source)->Frame(i);
      auto reference = whole.Frame(i);
      const bool good = frame.ok() && reference.ok() && testing::MaxAbsDiff(*frame, *reference) <= 3.0;
      if (good) {
        ++r.matching;
        continue;
      }
      if (!frame.ok()) {
        EXPECT_FALSE(frame.status().message().empty());
        ++r.failed;
      } else {
        ++r.wrong;
      }
      if (r.first_bad < 0) r.first_bad = i;
    }
    auto after = (*source)->Frame(r.listed);
    r.next_refused = !after.ok() && !after.status().message().empty();
    return r;
  }
};

TEST_F(TruncatedMp4, ServesTheFramesItHasOrFailsClearly) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  int inputs = 0, opened = 0;
  int64_t failed = 0, wrong = 0;
  for (const std::string layout : {"faststart", "moov_at_end"}) {
    const std::string full = MakeFull(layout);
    VideoOpenOptions options;
    options.use_index_cache = false;
    auto whole = VideoSource::Open(full, options);
    ASSERT_TRUE(whole.ok()) << whole.status().message();
    ASSERT_EQ((*whole)->info().frame_count, 100);
    EXPECT_TRUE((*whole)->info().damage.empty()) << (*whole)->info().damage;
    for (int percent : {50, 10, 25, 75, 95}) {
      SCOPED_TRACE(layout + " cut at " + std::to_string(percent) + "%");
      ++inputs;
      const CutResult r = Cut(full, **whole, percent);
      if (!r.opened) {
        // Failing is fine with a message naming the file (moov at the end is gone with the second half).
        EXPECT_NE(r.open_error.find(layout + "_" + std::to_string(percent) + ".mp4"), std::string::npos)
            << r.open_error;
        continue;
      }
      ++opened;
      EXPECT_LT(r.listed, 100);
      EXPECT_TRUE(r.damage_noted);
      EXPECT_TRUE(r.next_refused);
      // Everything before the last GOP (12 frames) ahead of the cut decodes to the original pixels.
      if (r.first_bad >= 0) EXPECT_GE(r.first_bad, r.listed - 12) << "frame " << r.first_bad << " of " << r.listed;
      failed += r.failed;
      wrong += r.wrong;
      std::printf("[ figures  ] truncated mp4 (%s, %d%%): %lld frames listed, %lld match the original, %lld refused, "
                  "%lld served with another frame's pixels\n",
                  layout.c_str(), percent, static_cast<long long>(r.listed), static_cast<long long>(r.matching),
                  static_cast<long long>(r.failed), static_cast<long long>(r.wrong));
    }
  }
  EXPECT_GE(opened, 4);  // the faststart cuts, at least
  std::printf("[ figures  ] truncated mp4: %d cut files, %d opened; tail frames: %lld refused with a message, %lld "
              "served with the wrong pixels (see the disabled TailFramesKeepTheirNumbers)\n",
              inputs, opened, static_cast<long long>(failed), static_cast<long long>(wrong));
}

// In a cut file the packets of the last B-frames before the cut can be missing while a later P-frame is present;
// numbered by sorted timestamp that P-frame took a missing frame's number (found by the reliability work). The
// index of a damaged file now ends at the first gap in the presentation times.
TEST_F(TruncatedMp4, TailFramesKeepTheirNumbers) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  const std::string full = MakeFull("faststart");
  VideoOpenOptions options;
  options.use_index_cache = false;
  auto whole = VideoSource::Open(full, options);
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  for (int percent : {50, 10, 25, 75, 95}) {
    SCOPED_TRACE("cut at " + std::to_string(percent) + "%");
    const CutResult r = Cut(full, **whole, percent);
    ASSERT_TRUE(r.opened) << r.open_error;
    EXPECT_EQ(r.wrong, 0) << r.listed << " frames listed, the first bad one is " << r.first_bad;
  }
}

TEST_F(HostileInputs, MeshesWithInfOrNanVerticesAreRejected) {
  std::string binary_stl(80, '\0');
  const uint32_t one = 1;
  binary_stl.append(reinterpret_cast<const char*>(&one), 4);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  binary_stl += Floats({0, 0, 1, 0, 0, 0, nan, 0, 0, 0, 10, 0});
  binary_stl.append(2, '\0');
  std::string binary_ply = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                           "property float y\nproperty float z\nelement face 1\n"
                           "property list uchar int vertex_indices\nend_header\n" +
                           Floats({0, 0, 0, std::numeric_limits<float>::infinity(), 0, 0, 0, 10, 0});
  binary_ply.push_back(3);
  for (int32_t i : {0, 1, 2}) binary_ply.append(reinterpret_cast<const char*>(&i), 4);
  Write("nan.bin", Floats({0, 0, 0, 10, nan, 0, 0, 10, 0}));
  struct Case {
    std::string name, content;
  };
  const Case cases[] = {
      {"nan.obj", "v 0 0 0\nv nan 0 0\nv 0 10 0\nf 1 2 3\n"},
      {"inf.obj", "v 0 0 0\nv 10 0 0\nv 0 inf 0\nf 1 2 3\n"},
      {"overflow.obj", "v 0 0 0\nv 1e39 0 0\nv 0 10 0\nf 1 2 3\n"},
      {"inf.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex -inf 0 0\nvertex 0 10 0\n"
                  "endloop\nendfacet\nendsolid t\n"},
      {"nan_binary.stl", binary_stl},
      {"inf_binary.ply", binary_ply},
      {"nan_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n10 0 0\n0 NaN 0\n3 0 1 2\n"},
      {"nan.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 10 0 0 0 nan 0\n"
                  "POLYGONS 1 4\n3 0 1 2\n"},
      {"nan.gltf", TriangleGltf("nan.bin")},
  };
  int rejected = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = Write(c.name, c.content);
    auto mesh = LoadMesh(path);
    ASSERT_FALSE(mesh.ok()) << "loaded " << mesh->NumVertices() << " vertices, first x " << mesh->positions[0].x();
    EXPECT_NE(mesh.status().message().find(path), std::string::npos) << mesh.status().message();
    EXPECT_NE(mesh.status().message().find("non-finite"), std::string::npos) << mesh.status().message();
    auto cloud = LoadPointCloud(path);
    EXPECT_FALSE(cloud.ok());
    ++rejected;
  }
  // The same files with finite values load (so the rejections above are about the values).
  Write("ok.bin", Floats(kTriangle));
  EXPECT_TRUE(LoadMesh(Write("ok.obj", "v 0 0 0\nv 10 0 0\nv 0 10 0\nf 1 2 3\n")).ok());
  auto gltf = LoadMesh(Write("ok.gltf", TriangleGltf("ok.bin")));
  ASSERT_TRUE(gltf.ok()) << gltf.status().message();
  EXPECT_EQ(gltf->NumFaces(), 1u);
  std::printf("[ figures  ] inf/NaN meshes: %d files in %zu formats rejected by LoadMesh and LoadPointCloud\n",
              rejected, size_t{6});
}

TEST_F(HostileInputs, GltfBufferUrisCannotLeaveTheirFolder) {
  Write("secret.bin", Floats(kTriangle));     // beside the model's folder
  Write("model/inside.bin", Floats(kTriangle));
  const std::string inside = Write("model/inside.gltf", TriangleGltf("inside.bin"));
  auto ok = LoadMesh(inside);
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->NumFaces(), 1u);
  Write("model/sub/deeper.bin", Floats(kTriangle));
  EXPECT_TRUE(LoadMesh(Write("model/sub_ref.gltf", TriangleGltf("sub/deeper.bin"))).ok());
  EXPECT_TRUE(LoadMesh(Write("model/dotdot_inside.gltf", TriangleGltf("sub/../inside.bin"))).ok());

  const std::string absolute = (dir_ / "secret.bin").string();
  const std::string uris[] = {"../secret.bin", "sub/../../secret.bin", absolute, "%2E%2E/secret.bin",
                              "../model/../secret.bin"};
  int refused = 0;
  for (const std::string& uri : uris) {
    SCOPED_TRACE(uri);
    const std::string path = Write("model/escape_" + std::to_string(refused) + ".gltf", TriangleGltf(uri));
    auto mesh = LoadMesh(path);
    ASSERT_FALSE(mesh.ok()) << "read a buffer outside the model's folder through uri " << uri;
    EXPECT_NE(mesh.status().message().find(path), std::string::npos) << mesh.status().message();
    ++refused;
  }
  // The plain escapes say why.
  auto mesh = LoadMesh((dir_ / "model" / "escape_0.gltf").string());
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.status().message().find("outside"), std::string::npos) << mesh.status().message();
  std::printf("[ figures  ] glTF URIs: %d escaping URIs refused, 3 inside the folder accepted\n", refused);
}

TEST_F(HostileInputs, CountsBeyondTheFileAreRefusedBeforeAllocating) {
  Write("tri.bin", Floats(kTriangle));
  const long rss_before = PeakRssKiB();
  struct Case {
    std::string name, content, expect;
  };
  const std::string bufferless =
      R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
 "accessors": [{"componentType": 5126, "count": 200000000, "type": "VEC3"}]})";
  const Case cases[] = {
      // 200 million VEC3 floats (4.8 GB as doubles) claimed over a 36-byte buffer.
      {"count.gltf", TriangleGltf("tri.bin", 200000000), "reads past the end"},
      {"bufferless.gltf", bufferless, "no buffer view"},
      {"vertices.ply", "ply\nformat ascii 1.0\nelement vertex 250000000\nproperty float x\nproperty float y\n"
                       "property float z\nend_header\n0 0 0\n", "too short"},
      {"points.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 50000000 float\n0 0 0\n",
       "ends before"},
      {"cells.vtk", "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 3 float\n" +
                        std::string(36, '\0') + "\nPOLYGONS 200000000 268000000\n", "ends before"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    auto mesh = LoadMesh(Write(c.name, c.content));
    ASSERT_FALSE(mesh.ok());
    EXPECT_NE(mesh.status().message().find(c.expect), std::string::npos) << mesh.status().message();
  }
  // None of them allocated anything like what they claimed.
  EXPECT_LT(PeakRssKiB() - rss_before, 256 * 1024) << "peak RSS grew by " << (PeakRssKiB() - rss_before) << " KiB";
}

TEST_F(HostileInputs, CalibrationImageSizesAreBounded) {
  const std::string K = "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                        "  data: [500, 0, 320, 0, 500, 256, 0, 0, 1]\n";
  struct Case {
    std::string name, content, expect;
  };
  const Case cases[] = {
      {"huge.yaml", "%YAML:1.0\n---\nimage_width: 100000\nimage_height: 100000\n" + K, "larger than"},
      {"beyond_int.yaml", "%YAML:1.0\n---\nimage_width: 1.0e20\nimage_height: 512\n" + K, "larger than"},
      // A matrix map whose rows x cols overflows int to 0 for an empty data list.
      {"rows_cols.yaml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 512\n"
                         "camera_matrix: {rows: 65536, cols: 65536, data: []}\n", "camera_matrix"},
      {"negative.yaml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 512\n"
                        "camera_matrix: {rows: -3, cols: -3, data: [500, 0, 320, 0, 500, 256, 0, 0, 1]}\n",
       "camera_matrix"},
  };
  const long rss_before = PeakRssKiB();
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    auto calibration = LoadCalibration(Write(c.name, c.content));
    ASSERT_FALSE(calibration.ok()) << calibration->left.width << "x" << calibration->left.height;
    EXPECT_NE(calibration.status().message().find(c.expect), std::string::npos) << calibration.status().message();
  }
  EXPECT_LT(PeakRssKiB() - rss_before, 256 * 1024);
  auto fine = LoadCalibration(Write("fine.yaml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 512\n" + K));
  ASSERT_TRUE(fine.ok()) << fine.status().message();
  EXPECT_EQ(fine->left.width, 640);
}

// fuzz_calibration (hardening run): a distortion matrix whose "rows" is not a number. OpenCV reads it as INT_MAX,
// and the "empty matrix" test multiplied rows by cols in int (UBSan: signed overflow). Now a clear error, in the
// mono and in the stereo (M1/D1) layout of the fuzzer's input.
TEST_F(HostileInputs, MatrixSizesThatAreNotNumbersAreRefused) {
  const std::string K = "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                        "  data: [500, 0, 320, 0, 500, 256, 0, 0, 1]\n";
  const std::string bad_rows = "  rows: x\n  cols: 5\n  dt: d\n  data: [-0.17, -0.11, 0, 0, 0]\n";
  auto mono = LoadCalibration(Write("mono.yaml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 512\n" + K +
                                                     "distortion_coefficients: !!opencv-matrix\n" + bad_rows));
  ASSERT_FALSE(mono.ok());
  EXPECT_NE(mono.status().message().find("distortion_coefficients"), std::string::npos) << mono.status().message();
  const std::string M1 = "M1: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                         "  data: [534.8, 0, 335.7, 0, 534.8, 240.7, 0, 0, 1]\n";
  auto stereo = LoadCalibration(Write("stereo.yaml", "%YAML:1.0\n" + M1 + "D1: !!opencv-matrix\n" + bad_rows));
  ASSERT_FALSE(stereo.ok());
  EXPECT_NE(stereo.status().message().find("D1"), std::string::npos) << stereo.status().message();
  // The second input of that run: "cols" damaged (OpenCV reserved rows x INT_MAX doubles, 17 GB, and ASan's shadow
  // of it grew the fuzzer past 2 GB) and sizes too large for any calibration: refused before OpenCV allocates.
  const long rss_before = PeakRssKiB();
  for (const std::string& sizes : {std::string("  rows: 1\n  cols: x\n"), std::string("  rows: 100000\n  cols: 100000\n"),
                                   std::string("  rows: 1\n  cols: 2000\n")}) {
    SCOPED_TRACE(sizes);
    auto big = LoadCalibration(Write("big.yaml", "%YAML:1.0\n" + M1 + "D1: !!opencv-matrix\n" + sizes +
                                                     "  dt: d\n  data: [-0.17, -0.11, 0, 0, 0]\n"));
    ASSERT_FALSE(big.ok());
    EXPECT_NE(big.status().message().find("D1"), std::string::npos) << big.status().message();
  }
  EXPECT_LT(PeakRssKiB() - rss_before, 256 * 1024) << "peak RSS grew by " << (PeakRssKiB() - rss_before) << " KiB";
  // Zero rows is still "no distortion".
  auto none = LoadCalibration(Write("none.yaml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 512\n" + K +
                                                     "distortion_coefficients: {rows: 0, cols: 5}\n"));
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_FALSE(none->left.HasDistortion());
}

TEST_F(HostileInputs, PoseTrackImageSizesAreBounded) {
  const std::string head = R"({"K": [[500, 0, 320], [0, 500, 256], [0, 0, 1]], "frames": [], )";
  auto huge = ReadPoseTrack(Write("huge.json", head + R"("width": 4000000000, "height": 512})"));
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.status().message().find("larger than"), std::string::npos) << huge.status().message();
  auto fine = ReadPoseTrack(Write("fine.json", head + R"("width": 640, "height": 512})"));
  ASSERT_TRUE(fine.ok()) << fine.status().message();
  EXPECT_EQ(fine->camera.width, 640);
}

}  // namespace
}  // namespace twinlabel
