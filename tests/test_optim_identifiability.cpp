// The identifiability analysis of a calibration's Jacobian (optim/identifiability).
#include "optim/identifiability.hpp"

#include <gtest/gtest.h>

namespace jumpsim::optim {
namespace {

TEST(Identifiability, AParameterNoResidualSeesIsNotDetermined) {
  // Three residuals of four parameters: p0 and p1 each alone, p2 only as p2 + p3 (so only that
  // sum is determined), and no residual moves p3 alone.
  Eigen::MatrixXd J(3, 4);
  J << 2, 0, 0, 0,  //
      0, 5, 0, 0,   //
      0, 0, 1, 1;
  const Identifiability id = identifiability(J, 1e-6);
  ASSERT_EQ(id.singular_values.size(), 3u);
  EXPECT_EQ(id.rank, 3);
  EXPECT_NEAR(id.singular_values[0], 5, 1e-12);
  EXPECT_NEAR(id.singular_values[1], 2, 1e-12);
  EXPECT_NEAR(id.singular_values[2], std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(id.determined[0], 1, 1e-12);
  EXPECT_NEAR(id.determined[1], 1, 1e-12);
  // p2 and p3 are each half in the determined direction (p2 + p3) / sqrt 2.
  EXPECT_NEAR(id.determined[2], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(id.determined[3], std::sqrt(0.5), 1e-12);
  EXPECT_STREQ(determined_verdict(id.determined[0]), "determined");
  EXPECT_STREQ(determined_verdict(id.determined[2]), "partly");
  // The third direction's combination names p2 and p3 with equal weights.
  ASSERT_EQ(id.combinations[2].size(), 2u);
  EXPECT_NEAR(std::abs(id.combinations[2][0].weight), std::sqrt(0.5), 1e-12);
}

TEST(Identifiability, ANearZeroSingularValueNamesItsCombination) {
  // p0 and p1 enter almost only as their difference: the sum's singular value is 1e-9 of the
  // largest, below rank_tol, so the sum is not determined and p2, seen by no residual, is not
  // either.
  Eigen::MatrixXd J(2, 3);
  J << 1, -1, 0,  //
      1 + 1e-9, -1 + 1e-9, 0;
  const Identifiability id = identifiability(J, 1e-6);
  EXPECT_EQ(id.rank, 1);
  EXPECT_LT(id.singular_values[1], 1e-8);
  EXPECT_NEAR(id.determined[0], std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(id.determined[2], 0, 1e-12);
  EXPECT_STREQ(determined_verdict(id.determined[2]), "not determined");
  ASSERT_EQ(id.combinations[1].size(), 2u);
  EXPECT_NEAR(id.combinations[1][0].weight, id.combinations[1][1].weight, 1e-6);  // the sum p0 + p1
}

TEST(Identifiability, AnEmptyJacobianGivesNothing) {
  const Identifiability id = identifiability(Eigen::MatrixXd(), 1e-6);
  EXPECT_EQ(id.rank, 0);
  EXPECT_TRUE(id.singular_values.empty());
}

}  // namespace
}  // namespace jumpsim::optim
