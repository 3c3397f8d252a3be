#include "app/describe.h"

namespace twinlabel::app {

StatusOr<nlohmann::json> DescribeMeshOrTwin(const std::string& path) {
  (void)path;
  return Status::Error("describing this kind of file is not implemented yet");
}

}  // namespace twinlabel::app
