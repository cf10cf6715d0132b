/* The shared numeric helpers (core/numeric.h): the one definition of the median (odd count:
 * the middle value; even count: the mean of the two middle values; none: NaN), the angle wrap,
 * the report formatting, the unit constants. */
#include <laser3d/core/numeric.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using laser3d::median;

TEST(Median, OddCountIsTheMiddleValue) {
  EXPECT_EQ(median(std::vector<double>{3, 1, 2}), 2.0);
  EXPECT_EQ(median(std::vector<double>{7}), 7.0);
  EXPECT_EQ(median(std::vector<double>{5, -1, 5, 9, 5}), 5.0);
}

TEST(Median, EvenCountIsTheMeanOfTheTwoMiddleValues) {
  EXPECT_EQ(median(std::vector<double>{4, 1, 3, 2}), 2.5);
  EXPECT_EQ(median(std::vector<double>{10, -10}), 0.0);
  EXPECT_EQ(median(std::vector<double>{1, 1, 2, 2}), 1.5);
  EXPECT_EQ(median(std::vector<float>{0.25f, 0.75f}), 0.5);
}

TEST(Median, EmptyIsNaN) {
  EXPECT_TRUE(std::isnan(median(std::vector<double>{})));
  EXPECT_TRUE(std::isnan(median(std::vector<float>{})));
}

TEST(Median, AgreesWithASortedCopyAndLeavesTheInputAlone) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-100, 100);
  for (int n = 1; n < 40; ++n) {
    std::vector<double> v(static_cast<size_t>(n));
    for (double &x : v) x = u(rng);
    const std::vector<double> before = v;
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    const double expected = n % 2 ? sorted[size_t(n / 2)]
                                  : 0.5 * (sorted[size_t(n / 2)] + sorted[size_t(n / 2 - 1)]);
    EXPECT_EQ(median(v), expected) << n;
    EXPECT_EQ(v, before);
  }
}

TEST(WrapDeg, BringsAnglesIntoZeroTo360) {
  EXPECT_EQ(laser3d::wrap_deg(0), 0.0);
  EXPECT_EQ(laser3d::wrap_deg(-90), 270.0);
  EXPECT_EQ(laser3d::wrap_deg(370), 10.0);
  EXPECT_EQ(laser3d::wrap_deg(-720), 0.0);
  EXPECT_DOUBLE_EQ(laser3d::wrap_deg(359.5 + 3 * 360), 359.5);
}

TEST(Fixed, PrintsTheGivenDecimals) {
  EXPECT_EQ(laser3d::fixed(1.23456), "1.235");
  EXPECT_EQ(laser3d::fixed(1.23456, 1), "1.2");
  EXPECT_EQ(laser3d::fixed(-0.5, 2), "-0.50");
  EXPECT_EQ(laser3d::fixed(2, 0), "2");
}

TEST(Units, DegreeAndMadConstants) {
  EXPECT_DOUBLE_EQ(180 * laser3d::kDeg, M_PI);
  /* 1 / Phi^-1(3/4): the MAD of a unit normal distribution is 0.6745 */
  EXPECT_NEAR(1.0 / laser3d::kMadToSigma, 0.67449, 1e-4);
}
