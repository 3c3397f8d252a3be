#include "app/describe.h"
#include "labelling/project_summary.h"

namespace twinlabel::app {

StatusOr<nlohmann::json> DescribeProject(const std::string& path) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(path, OpenMode::kReadOnly);
  if (!store.ok()) return store.status();
  StatusOr<nlohmann::json> doc = DescribeProjectJson(**store);
  if (!doc.ok()) return doc.status();
  (*doc)["path"] = path;
  return doc;
}

}  // namespace twinlabel::app
