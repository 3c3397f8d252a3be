#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "app/command.h"
#include "assets/calibration_io.h"
#include "assets/undistort_maps.h"
#include "assets/video_source.h"

namespace twinlabel::app {

void SetupFrame(CLI::App& command, Runner& run) {
  auto video = std::make_shared<std::string>();
  auto index = std::make_shared<int64_t>(0);
  auto out = std::make_shared<std::string>();
  auto calib = std::make_shared<std::string>();
  auto undistort = std::make_shared<bool>(false);
  command.add_option("VIDEO", *video, "video file or image folder")->required();
  command.add_option("--index", *index, "0-based frame number in presentation order")->required();
  command.add_option("--out", *out, "output image (PNG keeps the frame lossless)")->required();
  CLI::Option* calib_option =
      command.add_option("--calib", *calib, "calibration of the video's camera (for --undistort)");
  command.add_flag("--undistort", *undistort,
                   "write the undistorted frame (same K and size as the calibration, as cv::undistort)")
      ->needs(calib_option);
  run = [video, index, out, calib, undistort]() {
    auto source = VideoSource::Open(*video);
    if (!source.ok()) return Fail(source.status());
    auto frame = (*source)->Frame(*index);
    if (!frame.ok()) return Fail(frame.status().WithContext(*video));
    cv::Mat image = *frame;
    if (*undistort) {
      auto calibration = LoadCalibration(*calib, image.cols, image.rows);
      if (!calibration.ok()) return Fail(calibration.status().WithContext(*calib));
      const CameraModel& camera = calibration->left;
      if (camera.width != image.cols || camera.height != image.rows) {
        return Fail(*calib + " is for " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                    " images, the video is " + std::to_string(image.cols) + "x" + std::to_string(image.rows));
      }
      auto undistorted = UndistortImage(image, camera);
      if (!undistorted.ok()) return Fail(undistorted.status());
      image = *undistorted;
    }
    bool written = false;
    try {
      written = cv::imwrite(*out, image);
    } catch (const cv::Exception& error) {
      return Fail("cannot write " + *out + ": " + error.what());
    }
    if (!written) return Fail("cannot write " + *out + " (unknown image extension or folder not writable)");
    return kExitOk;
  };
}

}  // namespace twinlabel::app
