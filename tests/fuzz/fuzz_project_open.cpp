// Project open: the input is the .twinlabel file itself (seed it with real projects), opened read-only and read
// back through the store's queries.
#include "labelling/project_store.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = twinlabel::fuzz::WriteInput("p.twinlabel", data, size);
  for (const char* side : {"-wal", "-shm"}) std::filesystem::remove(path + side);
  auto store = twinlabel::ProjectStore::Open(path, twinlabel::OpenMode::kReadOnly);
  if (!store.ok()) return 0;
  auto sequences = (*store)->ListSequences();
  if (sequences.ok()) {
    for (const auto& s : *sequences) {
      (void)(*store)->ListKeyframes(s.id);
      (void)(*store)->ReadFramePoses(s.id);
      (void)(*store)->ListAnomalies(s.id);
      (void)(*store)->ReadTrackArrivals(s.id);
    }
  }
  (void)(*store)->Summarise();
  return 0;
}
