// SdpProblem (total_dim, BlockValue, IsValid) and SdpBuilder.
#include "gyrosyn/solvers/sdp_problem.h"

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "solvers/tiny_problems.h"

namespace gyrosyn::solvers {
namespace {

using ::testing::HasSubstr;

Eigen::SparseMatrix<double> Sparse(const Eigen::MatrixXd& dense) { return dense.sparseView(); }

// A valid hand-assembled problem: 2 variables, a 2×2 matrix block and a 2-entry diagonal block.
SdpProblem HandMade() {
  SdpProblem p;
  p.name = "hand";
  p.c = Eigen::Vector2d(1.0, -2.0);
  SdpBlock a;
  a.dim = 2;
  a.F0 = Sparse((Eigen::Matrix2d() << 1, 2, 2, 3).finished());
  a.vars = {0, 1};
  a.F = {Sparse((Eigen::Matrix2d() << 1, 0, 0, 0).finished()),
         Sparse((Eigen::Matrix2d() << 0, 1, 1, 4).finished())};
  SdpBlock d;
  d.dim = 2;
  d.diagonal = true;
  d.F0 = Sparse(Eigen::Vector2d(5, 6).asDiagonal().toDenseMatrix());
  d.vars = {1};
  d.F = {Sparse(Eigen::Vector2d(-1, 1).asDiagonal().toDenseMatrix())};
  p.blocks = {a, d};
  return p;
}

TEST(SdpProblemTest, TotalDimAndBlockValueFollowTheSdpaSignConvention) {
  const SdpProblem p = HandMade();
  std::string why;
  ASSERT_TRUE(p.IsValid(&why)) << why;
  EXPECT_EQ(p.num_vars(), 2);
  EXPECT_EQ(p.num_blocks(), 2);
  EXPECT_EQ(p.total_dim(), 4);
  const Eigen::Vector2d x(0.5, 3.0);
  // F(x) = x1 F1 + x2 F2 − F0.
  Eigen::Matrix2d expected;
  expected << 0.5 - 1, 3 - 2, 3 - 2, 12 - 3;
  EXPECT_TRUE(p.BlockValue(0, x).isApprox(expected, 1e-15));
  const Eigen::Matrix2d diagonal = Eigen::Vector2d(-3 - 5, 3 - 6).asDiagonal();
  EXPECT_TRUE(p.BlockValue(1, x).isApprox(diagonal, 1e-15));
}

struct InvalidCase {
  std::string name;
  std::function<void(SdpProblem*)> corrupt;
  std::string rule;
};

class SdpProblemInvalidTest : public ::testing::TestWithParam<InvalidCase> {};

TEST_P(SdpProblemInvalidTest, IsRejectedWithTheRule) {
  SdpProblem p = HandMade();
  GetParam().corrupt(&p);
  std::string why;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_THAT(why, HasSubstr(GetParam().rule));
  EXPECT_FALSE(p.IsValid(nullptr));  // no crash without an error string
}

INSTANTIATE_TEST_SUITE_P(
    Cases, SdpProblemInvalidTest,
    ::testing::Values(
        InvalidCase{"NoBlocks", [](SdpProblem* p) { p->blocks.clear(); }, "no blocks"},
        InvalidCase{"ZeroDim", [](SdpProblem* p) { p->blocks[0].dim = 0; }, "not positive"},
        InvalidCase{"WrongF0Size", [](SdpProblem* p) { p->blocks[0].F0.resize(3, 3); },
                    "expected a 2x2"},
        InvalidCase{"NonSquare", [](SdpProblem* p) { p->blocks[0].F[1].resize(2, 3); },
                    "expected a 2x2"},
        InvalidCase{"VarOutOfRange", [](SdpProblem* p) { p->blocks[1].vars = {2}; },
                    "out of range"},
        InvalidCase{"NegativeVar", [](SdpProblem* p) { p->blocks[1].vars = {-1}; }, "out of range"},
        InvalidCase{"VarsNotIncreasing",
                    [](SdpProblem* p) {
                      p->blocks[0].vars = {1, 1};
                    },
                    "strictly increasing"},
        InvalidCase{"VarsAndMatricesDisagree", [](SdpProblem* p) { p->blocks[0].vars.pop_back(); },
                    "matrices"},
        InvalidCase{"Asymmetric", [](SdpProblem* p) { p->blocks[0].F[1].coeffRef(0, 1) = 1.001; },
                    "not symmetric"},
        InvalidCase{"NotFinite",
                    [](SdpProblem* p) {
                      p->blocks[0].F0.coeffRef(1, 1) = std::numeric_limits<double>::infinity();
                    },
                    "not finite"},
        InvalidCase{"NanObjective",
                    [](SdpProblem* p) { p->c(1) = std::numeric_limits<double>::quiet_NaN(); },
                    "objective"},
        InvalidCase{"OffDiagonalInDiagonalBlock",
                    [](SdpProblem* p) {
                      p->blocks[1].F[0].coeffRef(0, 1) = 1.0;
                      p->blocks[1].F[0].coeffRef(1, 0) = 1.0;
                    },
                    "off-diagonal"}),
    [](const ::testing::TestParamInfo<InvalidCase>& info) { return info.param.name; });

TEST(SdpProblemTest, SymmetryToleranceIsRelative) {
  SdpProblem p = HandMade();
  // 1e-14 relative asymmetry on entries of size 1e6 is rounding, not an error.
  Eigen::Matrix2d big;
  big << 1e6, 1e6, 1e6 * (1 + 1e-14), 2e6;
  p.blocks[0].F[0] = Sparse(big);
  std::string why;
  EXPECT_TRUE(p.IsValid(&why)) << why;
  big(1, 0) = 1e6 * (1 + 1e-9);
  p.blocks[0].F[0] = Sparse(big);
  EXPECT_FALSE(p.IsValid(&why));
}

TEST(SdpBuilderTest, MirrorsAndSumsDuplicates) {
  SdpBuilder b(2);
  const int blk = b.AddBlock(3);
  const int lp = b.AddBlock(2, /*diagonal=*/true);
  EXPECT_EQ(blk, 0);
  EXPECT_EQ(lp, 1);
  b.SetObjective(1, 4.0);
  b.Add(blk, 0, 0, 2, 1.5);  // upper triangle
  b.Add(blk, 0, 2, 0, 0.5);  // the same entry from the lower triangle: summed
  b.Add(blk, 0, 1, 1, 2.0);
  b.Add(blk, 0, 1, 1, 3.0);    // diagonal duplicate: summed
  b.Add(blk, -1, 2, 1, -7.0);  // F0, lower triangle given
  b.Add(lp, 1, 1, 1, 9.0);
  const SdpProblem p = b.Build("built");
  std::string why;
  ASSERT_TRUE(p.IsValid(&why)) << why;
  EXPECT_EQ(p.name, "built");
  EXPECT_EQ(p.c, Eigen::Vector2d(0.0, 4.0));
  ASSERT_EQ(p.blocks[0].vars, std::vector<int>({0}));
  Eigen::Matrix3d f1 = Eigen::Matrix3d::Zero();
  f1(0, 2) = f1(2, 0) = 2.0;
  f1(1, 1) = 5.0;
  EXPECT_EQ(Eigen::MatrixXd(p.blocks[0].F[0]), Eigen::MatrixXd(f1));
  Eigen::Matrix3d f0 = Eigen::Matrix3d::Zero();
  f0(1, 2) = f0(2, 1) = -7.0;
  EXPECT_EQ(Eigen::MatrixXd(p.blocks[0].F0), Eigen::MatrixXd(f0));
  EXPECT_TRUE(p.blocks[1].diagonal);
  ASSERT_EQ(p.blocks[1].vars, std::vector<int>({1}));
  EXPECT_EQ(p.blocks[1].F[0].coeff(1, 1), 9.0);
  EXPECT_EQ(p.blocks[1].F0.rows(), 2);
  EXPECT_EQ(p.blocks[1].F0.nonZeros(), 0);
}

TEST(SdpBuilderTest, VariablesComeOutIncreasingAndCancelledEntriesVanish) {
  SdpBuilder b(4);
  const int blk = b.AddBlock(2);
  b.Add(blk, 3, 0, 0, 1.0);
  b.Add(blk, 1, 0, 1, 1.0);
  b.Add(blk, 2, 1, 1, 1.0);
  b.Add(blk, 2, 1, 1, -1.0);  // F_2 cancels to zero: variable 2 is not in the block
  b.Add(blk, 0, 1, 0, 0.0);   // explicit zero: ignored
  const SdpProblem p = b.Build();
  std::string why;
  ASSERT_TRUE(p.IsValid(&why)) << why;
  EXPECT_EQ(p.blocks[0].vars, std::vector<int>({1, 3}));
}

TEST(SdpBuilderTest, IndexErrorsAreProgrammingErrors) {
  SdpBuilder b(2);
  const int blk = b.AddBlock(2);
  const int lp = b.AddBlock(2, true);
  EXPECT_THROW(b.AddBlock(0), std::out_of_range);
  EXPECT_THROW(b.Add(2, 0, 0, 0, 1.0), std::out_of_range);
  EXPECT_THROW(b.Add(blk, 2, 0, 0, 1.0), std::out_of_range);
  EXPECT_THROW(b.Add(blk, -2, 0, 0, 1.0), std::out_of_range);
  EXPECT_THROW(b.Add(blk, 0, 2, 0, 1.0), std::out_of_range);
  EXPECT_THROW(b.Add(blk, 0, 0, -1, 1.0), std::out_of_range);
  EXPECT_THROW(b.Add(lp, 0, 0, 1, 1.0), std::out_of_range);
  EXPECT_THROW(b.SetObjective(2, 1.0), std::out_of_range);
  EXPECT_THROW(SdpBuilder(-1), std::out_of_range);
}

TEST(TinyProblemsTest, AreValidAndTheirMinimisersAreFeasibleWithTheStatedOptimum) {
  for (const testing::TinyProblem& t : testing::TinyProblems()) {
    SCOPED_TRACE(t.name);
    std::string why;
    ASSERT_TRUE(t.problem.IsValid(&why)) << why;
    if (t.status != SdpStatus::kOptimal) continue;
    ASSERT_EQ(t.x.size(), t.problem.num_vars());
    EXPECT_NEAR(t.problem.c.dot(t.x), t.objective, 1e-14);
    for (int j = 0; j < t.problem.num_blocks(); ++j) {
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(t.problem.BlockValue(j, t.x));
      EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12);
    }
  }
  // The Lyapunov minimiser solves AᵀP + PA + I = 0 exactly.
  const testing::TinyProblem lyap = testing::Lyapunov();
  EXPECT_NEAR(lyap.problem.BlockValue(0, lyap.x).norm(), 0.0, 1e-14);
}

}  // namespace
}  // namespace gyrosyn::solvers
