// Dense decompositions behind plain functions (dynamic-size double matrices), compiled once in linalg.cc.
//
// Why: every Eigen decomposition is a large template. Instantiated in each solver file they made
// lib/planar/planar_solver.cc the slowest file of the build (113 s at -O3, 271 s under ASan on this 2-core
// machine), and the same instantiations were repeated in lib/planar, lib/refplane and lib/viz. Here each one
// is instantiated once. Small fixed-size problems (2x2, 5x5) go through the same functions: a few
// microseconds more per call, nothing next to the solves they are part of.
//
// The sanitizer build compiles linalg.cc without instrumentation (Eigen's kernels are third-party code); the
// callers, and everything they do with the inputs and outputs, stay instrumented.
#pragma once

#include <Eigen/Core>

namespace rigrecon::linalg {

// Which singular vectors to compute: Eigen's flags (Eigen::ComputeThinU | Eigen::ComputeThinV,
// Eigen::ComputeFullU, Eigen::ComputeFullV, ...); 0 = singular values only.
struct Svd {
  Eigen::VectorXd singular_values;  // min(m, n), descending
  Eigen::MatrixXd U;                // m x (thin: min(m, n) | full: m), empty if not asked for
  Eigen::MatrixXd V;                // n x (thin: min(m, n) | full: n), empty if not asked for
};
// One-sided Jacobi SVD (accurate for small and ill-conditioned matrices).
Svd JacobiSvd(const Eigen::MatrixXd& A, unsigned int options = 0);
// Divide-and-conquer SVD (faster for large matrices; Jacobi below 16 columns).
Svd BdcSvd(const Eigen::MatrixXd& A, unsigned int options = 0);

// Symmetric eigen-decomposition of the self-adjoint A (lower triangle read): eigenvalues ascending, the
// eigenvectors as columns. ok = false if the iteration did not converge.
struct SymmetricEigen {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;  // empty when not asked for
  bool ok = false;
};
SymmetricEigen SymmetricEig(const Eigen::MatrixXd& A, bool vectors = true);

// Least squares X = argmin ||A X - B|| by column-pivoting Householder QR (rank-revealing; *rank, if given,
// is A's numerical rank by Eigen's default threshold).
Eigen::MatrixXd SolveLeastSquares(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int* rank = nullptr);
// Minimum-norm least squares by complete orthogonal decomposition (rank-deficient A).
Eigen::MatrixXd SolveMinNorm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);
// A X = B for square A by full-pivoting LU; *invertible (if given) tells whether A was.
Eigen::MatrixXd SolveFullPivLu(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool* invertible = nullptr);
// A X = B for symmetric positive (semi-)definite A by LDL^T with pivoting.
Eigen::MatrixXd SolveLdlt(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);
// Q of the Householder QR of A: thin (m x min(m, n)) or full (m x m).
Eigen::MatrixXd HouseholderQ(const Eigen::MatrixXd& A, bool thin = true);

}  // namespace rigrecon::linalg
