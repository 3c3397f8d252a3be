#include "tracking/hamming_matcher.h"

#include <climits>
#include <cstdint>
#include <cstring>
#include <opencv2/features2d.hpp>
#include <stdexcept>

namespace twinlabel {
namespace {

// Keeps the two smallest distances as cv::batchDistance does for K = 2: a distance enters only when strictly
// smaller than the second, and goes first only when the first is strictly larger, so ties keep the lower index.
// Inlined into a function compiled for popcount.
template <int kWords>
__attribute__((always_inline)) inline void Knn2Rows(const cv::Mat& query, const cv::Mat& train,
                                                    std::vector<std::vector<cv::DMatch>>* matches) {
  const int n = train.rows;
  for (int i = 0; i < query.rows; ++i) {
    uint64_t a[kWords];
    std::memcpy(a, query.ptr<uint8_t>(i), sizeof(a));
    int d0 = INT_MAX, d1 = INT_MAX, j0 = -1, j1 = -1;
    for (int j = 0; j < n; ++j) {
      uint64_t b[kWords];
      std::memcpy(b, train.ptr<uint8_t>(j), sizeof(b));
      int d = 0;
      for (int w = 0; w < kWords; ++w) d += __builtin_popcountll(a[w] ^ b[w]);
      if (d < d1) {
        if (d0 > d) {
          d1 = d0, j1 = j0;
          d0 = d, j0 = j;
        } else {
          d1 = d, j1 = j;
        }
      }
    }
    std::vector<cv::DMatch>& m = (*matches)[static_cast<size_t>(i)];
    m.clear();
    if (j0 >= 0) m.emplace_back(i, j0, 0, static_cast<float>(d0));
    if (j1 >= 0) m.emplace_back(i, j1, 0, static_cast<float>(d1));
  }
}

__attribute__((target("popcnt"))) void Knn2Popcnt32(const cv::Mat& q, const cv::Mat& t,
                                                   std::vector<std::vector<cv::DMatch>>* m) {
  Knn2Rows<4>(q, t, m);
}

bool HasPopcnt() {
  static const bool has = __builtin_cpu_supports("popcnt");
  return has;
}

}  // namespace

void MatchHammingKnn2(const cv::Mat& query, const cv::Mat& train, std::vector<std::vector<cv::DMatch>>* matches) {
  if (!matches) throw std::invalid_argument("MatchHammingKnn2: no output");
  matches->clear();
  if (query.empty()) return;
  if (query.type() != CV_8U || (!train.empty() && (train.type() != CV_8U || train.cols != query.cols)))
    throw std::invalid_argument("MatchHammingKnn2: CV_8U descriptors of one width are needed");
  matches->resize(static_cast<size_t>(query.rows));
  if (train.empty()) return;
  if (query.cols == 32 && HasPopcnt()) {
    Knn2Popcnt32(query, train, matches);
    return;
  }
  // Other widths, or a CPU without popcount: OpenCV's matcher.
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(query, train, *matches, 2);
  matches->resize(static_cast<size_t>(query.rows));
}

}  // namespace twinlabel
