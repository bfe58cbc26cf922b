// The shared steps of the coarse-to-fine searches: which coarse windows qualify and in which case, the lowest k by
// error with ties by position, and the clamped child windows in the order of their coarse windows.
#include "../../core/src/pyramid_search.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace grain::detail {
namespace {

using Positions = std::vector<std::size_t>;

TEST(PyramidSearch, QualifiesEveryWindowWithinTwiceTheToleranceOfTheBest) {
  const std::vector<double> errors{2.0, 1.0, 1.25, 1.75, 1.5};
  Positions qualifying;
  EXPECT_EQ(qualify_coarse(errors, 0.25, 1, 5, qualifying), CoarseCandidates::Qualifying);
  EXPECT_EQ(qualifying, (Positions{1, 2, 4}));  // limit 1.5, inclusive
}

TEST(PyramidSearch, TellsTooFewAndTooManyFromTheLimits) {
  const std::vector<double> errors{1.0, 1.0, 9.0, 1.0, 9.0};
  Positions qualifying;
  EXPECT_EQ(qualify_coarse(errors, 0.0, 4, 8, qualifying), CoarseCandidates::TooFew);
  EXPECT_EQ(qualifying, (Positions{0, 1, 3}));
  EXPECT_EQ(qualify_coarse(errors, 0.0, 3, 3, qualifying), CoarseCandidates::Qualifying);
  EXPECT_EQ(qualify_coarse(errors, 0.0, 1, 2, qualifying), CoarseCandidates::TooMany);
  EXPECT_EQ(qualifying, (Positions{0, 1, 3}));
}

TEST(PyramidSearch, KeepsTheLowestErrorsWithTiesByPositionSortedByPosition) {
  const std::vector<double> errors{3.0, 1.0, 2.0, 1.0, 5.0};
  Positions positions{4, 3, 2, 1, 0};
  keep_lowest(positions, errors, 3);
  EXPECT_EQ(positions, (Positions{1, 2, 3}));
  positions = {4, 0, 2};
  keep_lowest(positions, errors, 1);
  EXPECT_EQ(positions, (Positions{2}));
  positions = {4, 0};
  keep_lowest(positions, errors, 10);  // fewer than asked: all, sorted
  EXPECT_EQ(positions, (Positions{0, 4}));
}

TEST(PyramidSearch, ChildWindowsAreClampedAndFollowTheOrderOfTheirCoarseWindows) {
  Positions out{99};
  // Coarse 3 x 3, fine 6 x 6, per axis 2c - 1 .. 2c + 2: coarse (2, 2) reaches fine 3..5, coarse (0, 0) 0..2.
  child_positions(Positions{8, 0}, {3, 3}, {6, 6}, ChildWindow{2, 1, 2}, out);
  EXPECT_EQ(out, (Positions{21, 22, 23, 27, 28, 29, 33, 34, 35, 0, 1, 2, 6, 7, 8, 12, 13, 14}));
  // Within half a cell of 4c: coarse (1, 0) of a 2 x 1 grid on a fine 7 x 3 grid.
  child_positions(Positions{1}, {2, 1}, {7, 3}, ChildWindow{4, 2, 2}, out);
  EXPECT_EQ(out, (Positions{2, 3, 4, 5, 6, 9, 10, 11, 12, 13, 16, 17, 18, 19, 20}));
}

TEST(PyramidSearch, SortUniqueDropsTheRepeatsOfOverlappingWindows) {
  Positions positions{5, 1, 5, 3, 1};
  sort_unique(positions);
  EXPECT_EQ(positions, (Positions{1, 3, 5}));
}

}  // namespace
}  // namespace grain::detail
