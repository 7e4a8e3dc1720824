// Each wrapper against the defining property of its decomposition on random matrices (fixed seed).
#include "linalg/linalg.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace rigrecon::linalg {
namespace {

Eigen::MatrixXd Random(int m, int n, unsigned seed) {
  std::srand(seed);
  return Eigen::MatrixXd::Random(m, n);
}

TEST(Linalg, SvdsReconstructTheMatrixAndAgree) {
  for (auto [m, n] : {std::pair{7, 4}, std::pair{4, 7}, std::pair{40, 30}, std::pair{2, 2}}) {
    const Eigen::MatrixXd A = Random(m, n, 3);
    const Svd j = JacobiSvd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Svd b = BdcSvd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
    EXPECT_LT((j.U * j.singular_values.asDiagonal() * j.V.transpose() - A).norm(), 1e-12 * A.norm());
    EXPECT_LT((b.U * b.singular_values.asDiagonal() * b.V.transpose() - A).norm(), 1e-12 * A.norm());
    EXPECT_LT((j.singular_values - b.singular_values).norm(), 1e-12 * A.norm());
    for (Eigen::Index i = 1; i < j.singular_values.size(); ++i) EXPECT_GE(j.singular_values[i - 1], j.singular_values[i]);
  }
  const Eigen::MatrixXd A = Random(6, 3, 4);
  const Svd full = JacobiSvd(A, Eigen::ComputeFullV);
  EXPECT_EQ(full.V.rows(), 3);
  EXPECT_EQ(full.V.cols(), 3);
  EXPECT_EQ(full.U.size(), 0);
  EXPECT_EQ(JacobiSvd(A).U.size() + JacobiSvd(A).V.size(), 0);
}

TEST(Linalg, SymmetricEigenIsAscendingAndDiagonalises) {
  const Eigen::MatrixXd R = Random(5, 5, 5);
  const Eigen::MatrixXd S = R * R.transpose();
  const SymmetricEigen e = SymmetricEig(S);
  ASSERT_TRUE(e.ok);
  EXPECT_LT((e.vectors * e.values.asDiagonal() * e.vectors.transpose() - S).norm(), 1e-12 * S.norm());
  for (Eigen::Index i = 1; i < e.values.size(); ++i) EXPECT_LE(e.values[i - 1], e.values[i]);
  EXPECT_EQ(SymmetricEig(S, false).vectors.size(), 0);
  EXPECT_LT((SymmetricEig(S, false).values - e.values).norm(), 1e-12 * S.norm());
}

TEST(Linalg, Solvers) {
  const Eigen::MatrixXd A = Random(8, 3, 6);
  const Eigen::VectorXd x = Eigen::Vector3d(1, -2, 3);
  const Eigen::VectorXd b = A * x;
  int rank = 0;
  EXPECT_LT((SolveLeastSquares(A, b, &rank) - x).norm(), 1e-12);
  EXPECT_EQ(rank, 3);
  Eigen::MatrixXd A2 = A;
  A2.col(2) = A2.col(0) + A2.col(1);
  SolveLeastSquares(A2, b, &rank);
  EXPECT_EQ(rank, 2);
  EXPECT_LT((SolveMinNorm(A, b) - x).norm(), 1e-12);
  // Rank-deficient: the minimum-norm solution of [1 1] x = 2 is (1, 1).
  EXPECT_LT((SolveMinNorm(Eigen::RowVector2d(1, 1), Eigen::VectorXd::Constant(1, 2.0)) - Eigen::Vector2d(1, 1)).norm(), 1e-12);
  const Eigen::MatrixXd Q = Random(4, 4, 7);
  bool inv = false;
  EXPECT_LT((Q * SolveFullPivLu(Q, Eigen::MatrixXd::Identity(4, 4), &inv) - Eigen::MatrixXd::Identity(4, 4)).norm(), 1e-10);
  EXPECT_TRUE(inv);
  SolveFullPivLu(Eigen::MatrixXd::Zero(3, 3), Eigen::MatrixXd::Identity(3, 3), &inv);
  EXPECT_FALSE(inv);
  const Eigen::MatrixXd P = Q * Q.transpose() + Eigen::MatrixXd::Identity(4, 4);
  EXPECT_LT((P * SolveLdlt(P, Eigen::MatrixXd::Identity(4, 4)) - Eigen::MatrixXd::Identity(4, 4)).norm(), 1e-10);
  const Eigen::MatrixXd T = Random(6, 3, 8);
  const Eigen::MatrixXd H = HouseholderQ(T);
  const Eigen::MatrixXd Hf = HouseholderQ(T, false);
  EXPECT_EQ(Hf.cols(), 6);
  EXPECT_LT((Hf.transpose() * Hf - Eigen::MatrixXd::Identity(6, 6)).norm(), 1e-12);
  EXPECT_LT((Hf.leftCols(3) - H).norm(), 1e-12);
  EXPECT_EQ(H.cols(), 3);
  EXPECT_LT((H.transpose() * H - Eigen::MatrixXd::Identity(3, 3)).norm(), 1e-12);
  EXPECT_LT((H * (H.transpose() * T) - T).norm(), 1e-12);  // same column space
}

}  // namespace
}  // namespace rigrecon::linalg
