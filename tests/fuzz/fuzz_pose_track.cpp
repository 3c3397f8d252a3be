// Pose-track JSON reader.
#include "assets/pose_track.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = twinlabel::fuzz::WriteInput("track.json", data, size);
  (void)twinlabel::ReadPoseTrack(path);
  return 0;
}
