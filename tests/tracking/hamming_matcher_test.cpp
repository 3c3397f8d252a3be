#include "tracking/hamming_matcher.h"

#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>

namespace twinlabel {
namespace {

// Random ORB-sized descriptors with exact duplicates among the train rows (ties) and one query copied from a train
// row (distance 0).
void MakeDescriptors(cv::Mat* query, cv::Mat* train) {
  cv::RNG rng(7);
  *query = cv::Mat(300, 32, CV_8U);
  *train = cv::Mat(200, 32, CV_8U);
  rng.fill(*query, cv::RNG::UNIFORM, 0, 256);
  rng.fill(*train, cv::RNG::UNIFORM, 0, 256);
  for (int i = 0; i < 40; ++i) train->row(i).copyTo(train->row(i + 100));
  train->row(5).copyTo(query->row(3));
}

TEST(HammingMatcher, GivesTheNeighboursOfOpenCVsBruteForceMatcherTiesIncluded) {
  cv::Mat query, train;
  MakeDescriptors(&query, &train);
  std::vector<std::vector<cv::DMatch>> expected, found;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(query, train, expected, 2);
  MatchHammingKnn2(query, train, &found);
  ASSERT_EQ(found.size(), expected.size());
  int ties = 0;
  for (size_t i = 0; i < found.size(); ++i) {
    ASSERT_EQ(found[i].size(), expected[i].size()) << i;
    for (size_t k = 0; k < found[i].size(); ++k) {
      EXPECT_EQ(found[i][k].queryIdx, expected[i][k].queryIdx);
      EXPECT_EQ(found[i][k].trainIdx, expected[i][k].trainIdx) << i << " " << k;
      EXPECT_EQ(found[i][k].distance, expected[i][k].distance);
    }
    if (found[i][0].distance == found[i][1].distance) ++ties;
  }
  EXPECT_GT(ties, 0) << "the data should exercise ties";
  EXPECT_EQ(found[3][0].trainIdx, 5);
  EXPECT_EQ(found[3][0].distance, 0.0f);
}

TEST(HammingMatcher, OneTrainRowGivesOneNeighbourAndNoneGivesNone) {
  cv::Mat query, train;
  MakeDescriptors(&query, &train);
  std::vector<std::vector<cv::DMatch>> found;
  MatchHammingKnn2(query, train.rowRange(0, 1), &found);
  ASSERT_EQ(found.size(), static_cast<size_t>(query.rows));
  for (const auto& m : found) EXPECT_EQ(m.size(), 1u);
  MatchHammingKnn2(query, cv::Mat(), &found);
  ASSERT_EQ(found.size(), static_cast<size_t>(query.rows));
  for (const auto& m : found) EXPECT_TRUE(m.empty());
  EXPECT_THROW(MatchHammingKnn2(query, cv::Mat(10, 16, CV_8U, cv::Scalar(0)), &found), std::invalid_argument);
}

}  // namespace
}  // namespace twinlabel
