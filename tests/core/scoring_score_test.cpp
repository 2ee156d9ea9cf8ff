// SPDX-License-Identifier: MIT
#include "coconav/scoring/score.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace coconav {
namespace scoring_score_test {
namespace {

TEST(IndividualError, EuclideanDistance) {
  // (4, 6) - (1, 2) = (3, 4): norm 5.
  EXPECT_DOUBLE_EQ(individual_error(Vec2(4, 6), Vec2(1, 2)), 5.0);
  EXPECT_DOUBLE_EQ(individual_error(Vec2(1, 1), Vec2(1, 1)), 0.0);
}

TEST(JointScore, StackedAndMaxByHand) {
  const double d[] = {3.0, 4.0, 12.0};
  // sqrt(9 + 16 + 144) = sqrt(169) = 13.
  EXPECT_DOUBLE_EQ(joint_score(d, 3, JointScore::kStacked), 13.0);
  EXPECT_DOUBLE_EQ(joint_score(d, 3, JointScore::kMax), 12.0);
  // One pedestrian: both scores are the error itself.
  EXPECT_DOUBLE_EQ(joint_score(d, 1, JointScore::kStacked), 3.0);
  EXPECT_DOUBLE_EQ(joint_score(d, 1, JointScore::kMax), 3.0);
}

TEST(JointScore, EmptyZeroNanAndInfinity) {
  EXPECT_EQ(joint_score(nullptr, 0, JointScore::kStacked), 0.0);
  const double z[] = {0.0, 0.0};
  EXPECT_EQ(joint_score(z, 2, JointScore::kStacked), 0.0);
  const double n[] = {1.0, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_TRUE(std::isnan(joint_score(n, 2, JointScore::kStacked)));
  EXPECT_TRUE(std::isnan(joint_score(n, 2, JointScore::kMax)));
  const double i[] = {1.0, std::numeric_limits<double>::infinity()};
  EXPECT_TRUE(std::isinf(joint_score(i, 2, JointScore::kStacked)));
}

TEST(JointScore, NoOverflowForHugeErrors) {
  // Naive sum of squares of 1e200 overflows; the scaled form gives 1e200 * sqrt(2).
  const double d[] = {1e200, 1e200};
  EXPECT_NEAR(joint_score(d, 2, JointScore::kStacked) / 1e200, std::sqrt(2.0), 1e-15);
}

TEST(JointScore, ToString) {
  EXPECT_EQ(std::string(to_string(JointScore::kStacked)), "stacked");
  EXPECT_EQ(std::string(to_string(JointScore::kMax)), "max");
}

TEST(JointScore, DominanceHoldsOnRandomInputs) {
  // Property (Eq. compact_score_dominance): d_j <= s for every j, both kinds, exactly; and the
  // stacked score is at least the max score and at most sqrt(n) times it.
  std::mt19937 rng(20240601);
  std::uniform_int_distribution<int> count(1, 64);
  std::uniform_int_distribution<int> exponent(-300, 300);
  std::uniform_real_distribution<double> mant(0.0, 1.0);
  std::vector<double> d(64);
  for (int trial = 0; trial < 20000; ++trial) {
    const int n = count(rng);
    const int e = exponent(rng);
    for (int j = 0; j < n; ++j) {
      const double mag = (trial % 3 == 0) ? std::ldexp(mant(rng), e) : 10.0 * mant(rng);
      d[static_cast<std::size_t>(j)] = mag;
    }
    const double s = joint_score(d.data(), n, JointScore::kStacked);
    const double m = joint_score(d.data(), n, JointScore::kMax);
    for (int j = 0; j < n; ++j) {
      ASSERT_LE(d[static_cast<std::size_t>(j)], s);
      ASSERT_LE(d[static_cast<std::size_t>(j)], m);
    }
    ASSERT_LE(m, s);
    ASSERT_LE(s, m * std::sqrt(static_cast<double>(n)) * (1.0 + 1e-12));
  }
}

}  // namespace
}  // namespace scoring_score_test
}  // namespace coconav
