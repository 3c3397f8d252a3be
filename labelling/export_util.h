#pragma once
// Small pieces shared by the dataset exporters: atomic file writes, image verification, number formatting.
#include <deque>
#include <future>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "core/status.h"

namespace twinlabel::export_util {

// Encodes `image` by extension and writes it through a temporary file renamed into place, so an interrupted run
// never leaves a truncated file under the final name.
Status WriteImageAtomic(const std::string& path, const cv::Mat& image, const std::vector<int>& params = {});
// Writes text the same way.
Status WriteTextAtomic(const std::string& path, const std::string& text);
// True when `path` exists and decodes to an image of the expected size (a finished file of an earlier run).
bool IsFinishedImage(const std::string& path, int width, int height);
// Shortest text that reads back as the same double.
std::string Num(double v);
// "r00 r01 ... r22 tx ty tz" style list of the 12 pose values (R row-major, t mm) with a separator.
std::string PoseValues(const Rigid3& pose, const std::string& sep);
// `s` with every character other than letters, digits, '-', '_' and '.' replaced by '_' ("unnamed" when empty).
std::string SafeName(std::string s);
// One file or folder name per sequence (name, id), prefixed: SafeName(name), with "_<id>" appended to every name
// that shares it with another sequence (compared case-insensitively, as some disks do), so two sequences never
// share a file; refused, naming both, when that still leaves a clash.
StatusOr<std::vector<std::string>> SequenceFileNames(const std::vector<std::pair<std::string, int64_t>>& sequences,
                                                     const std::string& prefix);
// Creates a folder and its parents, with a message naming it on failure.
Status MakeDirs(const std::string& dir);

// Waits, at scope exit, for every future still in `queue`: declared after the state that queued tasks point to,
// it keeps an early return from destroying that state while a pool thread still uses it.
template <typename T>
class WaitOnExit {
 public:
  explicit WaitOnExit(std::deque<std::future<T>>& queue) : queue_(queue) {}
  ~WaitOnExit() {
    for (std::future<T>& f : queue_)
      if (f.valid()) f.wait();
  }
  WaitOnExit(const WaitOnExit&) = delete;
  WaitOnExit& operator=(const WaitOnExit&) = delete;

 private:
  std::deque<std::future<T>>& queue_;
};

}  // namespace twinlabel::export_util
