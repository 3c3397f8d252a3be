#pragma once
// Brute-force two-nearest-neighbour matching of binary descriptors (ORB) by Hamming distance, with the results of
// cv::BFMatcher(cv::NORM_HAMMING).knnMatch(query, train, matches, 2) (same neighbours, same order, ties to the lower
// train index) at a fraction of its cost: the distances are counted with the CPU's popcount on 64-bit words.
#include <opencv2/core.hpp>
#include <opencv2/core/types.hpp>
#include <vector>

namespace twinlabel {

// For each query row (CV_8U descriptors, one per row, of the same width as the train rows), its nearest train row
// and the second nearest, best first (fewer when the train set has fewer rows; none when it is empty).
void MatchHammingKnn2(const cv::Mat& query, const cv::Mat& train, std::vector<std::vector<cv::DMatch>>* matches);

}  // namespace twinlabel
