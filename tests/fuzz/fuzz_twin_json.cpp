// Twin description (twin.json) reader; the structures it names are looked up beside it (a small valid PLY is
// provided as "a.ply" so that the fuzzer can reach the structure code).
#include "assets/twin_io.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool ply_written = [] {
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n10 0 0\n0 10 0\n3 0 1 2\n";
    twinlabel::fuzz::WriteInput("a.ply", reinterpret_cast<const uint8_t*>(ply.data()), ply.size());
    return true;
  }();
  (void)ply_written;
  const std::string path = twinlabel::fuzz::WriteInput("twin.json", data, size);
  (void)twinlabel::LoadTwin(path);
  return 0;
}
