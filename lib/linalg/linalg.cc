#include "linalg/linalg.h"

#include <algorithm>

#include <Eigen/Dense>

namespace rigrecon::linalg {
namespace {

template <class Decomposition>
Svd Collect(const Decomposition& d, unsigned int options) {
  Svd out;
  out.singular_values = d.singularValues();
  if (options & (Eigen::ComputeThinU | Eigen::ComputeFullU)) out.U = d.matrixU();
  if (options & (Eigen::ComputeThinV | Eigen::ComputeFullV)) out.V = d.matrixV();
  return out;
}

}  // namespace

Svd JacobiSvd(const Eigen::MatrixXd& A, unsigned int options) {
  return Collect(Eigen::JacobiSVD<Eigen::MatrixXd>(A, options), options);
}

Svd BdcSvd(const Eigen::MatrixXd& A, unsigned int options) {
  return Collect(Eigen::BDCSVD<Eigen::MatrixXd>(A, options), options);
}

SymmetricEigen SymmetricEig(const Eigen::MatrixXd& A, bool vectors) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A, vectors ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
  SymmetricEigen out;
  out.ok = eig.info() == Eigen::Success;
  if (!out.ok) return out;
  out.values = eig.eigenvalues();
  if (vectors) out.vectors = eig.eigenvectors();
  return out;
}

Eigen::MatrixXd SolveLeastSquares(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int* rank) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (rank) *rank = static_cast<int>(qr.rank());
  return qr.solve(B);
}

Eigen::MatrixXd SolveMinNorm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return A.completeOrthogonalDecomposition().solve(B);
}

Eigen::MatrixXd SolveFullPivLu(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool* invertible) {
  Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (invertible) *invertible = lu.isInvertible();
  return lu.solve(B);
}

Eigen::MatrixXd SolveLdlt(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) { return A.ldlt().solve(B); }

Eigen::MatrixXd HouseholderQ(const Eigen::MatrixXd& A, bool thin) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  return qr.householderQ() * Eigen::MatrixXd::Identity(A.rows(), thin ? std::min(A.rows(), A.cols()) : A.rows());
}

}  // namespace rigrecon::linalg
