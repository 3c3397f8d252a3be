// Calibration readers: OpenCV YAML/XML and the scikit-surgery text files (first byte picks the suffix).
#include "assets/calibration_io.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kNames[] = {"calib.yaml", "calib.xml", "calib.intrinsic.txt", "calib.json"};
  const std::string path = twinlabel::fuzz::WriteInput(kNames[data[0] % 4], data + 1, size - 1);
  (void)twinlabel::LoadCalibration(path);
  (void)twinlabel::LoadCalibration(path, 640, 480);
  return 0;
}
