#include "app/batch_manifest.h"

#include <fcntl.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

namespace twinlabel::app {
namespace fs = std::filesystem;

namespace {

constexpr const char* kSuffix = ".twinlabel";

// Every project file below `folder`, sorted (hidden folders skipped).
std::vector<fs::path> ProjectsBelow(const fs::path& folder) {
  std::vector<fs::path> out;
  std::error_code ec;
  fs::recursive_directory_iterator it(folder, fs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    if (it->is_directory(ec) && p.filename().string().rfind('.', 0) == 0) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file(ec) && p.extension() == kSuffix) out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string Label(const fs::path& project, const fs::path& base) {
  fs::path rel = project.lexically_relative(base);
  if (rel.empty() || *rel.begin() == "..") rel = project.relative_path();
  std::string label = rel.replace_extension().generic_string();
  for (char& c : label)
    if (c == '/' || c == ' ' || c == ':') c = '_';
  return label;
}

}  // namespace

StatusOr<BatchManifest> ReadBatchManifest(const std::string& path) {
  BatchManifest m;
  m.source = path;
  std::error_code ec;
  const fs::path source = fs::absolute(path).lexically_normal();
  std::vector<fs::path> found;
  if (fs::is_directory(source, ec)) {
    m.base = source.string();
    m.default_state = (source / ".twinlabel-batch-state").string();
    found = ProjectsBelow(source);
    if (found.empty()) return Status::Error("the folder " + path + " holds no *.twinlabel project");
  } else {
    std::ifstream in(source);
    if (!in) return Status::Error("cannot read the manifest " + path);
    m.base = source.parent_path().string();
    m.default_state = source.string() + ".batch-state";
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
      if (const size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
      line.erase(0, line.find_first_not_of(" \t\r"));
      line.erase(line.find_last_not_of(" \t\r") + 1);
      if (line.empty()) continue;
      const fs::path p = fs::path(line).is_absolute() ? fs::path(line) : fs::path(m.base) / line;
      if (fs::is_directory(p, ec)) {
        const std::vector<fs::path> below = ProjectsBelow(p);
        if (below.empty())
          return Status::Error(path + " line " + std::to_string(number) + ": the folder " + line +
                               " holds no *.twinlabel project");
        found.insert(found.end(), below.begin(), below.end());
      } else {
        found.push_back(p);  // a missing project fails as that project, not the whole batch
      }
    }
    if (found.empty()) return Status::Error("the manifest " + path + " lists no project");
  }
  std::set<std::string> seen, labels;
  for (const fs::path& p : found) {
    const fs::path normal = p.lexically_normal();
    if (!seen.insert(normal.string()).second) {
      m.warnings.push_back("project " + normal.string() + " is listed twice; it runs once");
      continue;
    }
    BatchProject project{normal.string(), Label(normal, m.base)};
    if (!labels.insert(project.label).second)
      return Status::Error("two projects of " + path + " would share the output name '" + project.label + "'");
    m.projects.push_back(std::move(project));
  }
  return m;
}

StatusOr<BatchState> BatchState::Load(const std::string& path) {
  BatchState state;
  state.path_ = path;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || !j.contains("project") || !j.contains("step") || !j.contains("audit_id")) continue;
    BatchStateEntry e;
    try {
      e.project = j.at("project").get<std::string>();
      e.step = j.at("step").get<std::string>();
      e.project_created_at = j.value("project_created_at", "");
      e.audit_id = j.at("audit_id").get<int64_t>();
      e.finished_at = j.value("finished_at", "");
      e.seconds = j.value("seconds", 0.0);
    } catch (const nlohmann::json::exception&) {
      continue;
    }
    state.entries_[e.project + '\n' + e.step] = e;
  }
  return state;
}

const BatchStateEntry* BatchState::Find(const std::string& project, const std::string& step) const {
  auto it = entries_.find(project + '\n' + step);
  return it == entries_.end() ? nullptr : &it->second;
}

Status BatchState::Append(const BatchStateEntry& e) {
  const nlohmann::json j = {{"project", e.project},     {"step", e.step},
                            {"project_created_at", e.project_created_at},
                            {"audit_id", e.audit_id},   {"finished_at", e.finished_at},
                            {"seconds", e.seconds}};
  std::string line = j.dump() + "\n";
  const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return Status::Error("cannot write the batch state " + path_);
  // A line torn by a kill during its write is ended first, so that it does not swallow this one.
  const off_t size = ::lseek(fd, 0, SEEK_END);
  char last = '\n';
  if (size > 0 && ::pread(fd, &last, 1, size - 1) == 1 && last != '\n') line.insert(line.begin(), '\n');
  const ssize_t n = ::write(fd, line.data(), line.size());
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (n != static_cast<ssize_t>(line.size()) || !synced)
    return Status::Error("cannot write the batch state " + path_ + " (disk full?)");
  entries_[e.project + '\n' + e.step] = e;
  return Status::Ok();
}

}  // namespace twinlabel::app
