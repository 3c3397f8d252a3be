#pragma once
// The inputs and the memory of `twinlabel batch`: the manifest (a text file with one project path per line, or a
// folder holding projects) and the state journal, one JSON line appended (and synced) per finished project and step,
// so that a batch interrupted at any point, even by kill -9, resumes without redoing finished work or losing any.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/status.h"

namespace twinlabel::app {

struct BatchProject {
  std::string path;   // absolute, lexically normal
  std::string label;  // unique name for outputs and logs: the path below the manifest's folder, '/' -> '_'
};

struct BatchManifest {
  std::string source;  // the manifest file or folder as given
  std::string base;    // folder that relative lines and labels are taken from
  std::vector<BatchProject> projects;  // in manifest order (a folder: sorted), duplicates dropped
  std::vector<std::string> warnings;   // duplicate lines
  std::string default_state;  // "<manifest>.batch-state", or "<folder>/.twinlabel-batch-state"
};

// A manifest file lists one project per line (absolute, or relative to the manifest's folder; '#' starts a comment;
// a line naming a folder stands for every *.twinlabel below it); a folder stands for every *.twinlabel below it.
StatusOr<BatchManifest> ReadBatchManifest(const std::string& path);

// One finished (project, step): the project's last audit id after the step. The project is unchanged, and the step
// up to date, while its last audit id is still that one (every change of a project adds an audit row).
struct BatchStateEntry {
  std::string project;  // absolute path
  std::string step;     // the step and the options its result depends on, e.g. "export:regression:224:/out/p01"
  std::string project_created_at;
  int64_t audit_id = 0;
  std::string finished_at;
  double seconds = 0.0;
};

class BatchState {
 public:
  // Reads the journal (a missing file is an empty state; a torn last line, from a kill, is ignored).
  static StatusOr<BatchState> Load(const std::string& path);
  const BatchStateEntry* Find(const std::string& project, const std::string& step) const;
  // Appends the entry as one line and syncs it to disk before returning.
  [[nodiscard]] Status Append(const BatchStateEntry& entry);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::map<std::string, BatchStateEntry> entries_;  // by project + '\n' + step; the last line wins
};

}  // namespace twinlabel::app
