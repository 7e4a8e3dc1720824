// Null space of the reference-plane matrix S (docs/math.md §B.2-B.3), dense and sparse. Internal to lib/refplane:
// no SuiteSparse type appears here (the CHOLMOD state lives behind a pointer in refplane_null_space.cc).
//
// S (2 #obs x 3(n+m)) is given as observation blocks: block (i, j, A) is the 2x3 matrix A placed at +A in
// the columns of point i (3i..3i+2) and at -A in the columns of centre j (3n+3j..3n+3j+2), so its residual is
// A (P_i - Q_j). The three translations t_c = (e_c, ..., e_c) are exact null vectors of every such S.
//
// Both paths return the unit vector z minimising |S z| over span(t_x, t_y, t_z)^perp (B.3) and the smallest
// singular values of S in ascending order with the three trivial zeros first.
//
// Dense path: BDCSVD of S (full V when S has fewer rows than columns); the right singular vectors of the
// 4 smallest singular values, projected onto the complement of the translations; z = dominant direction.
//
// Sparse path (choice and reason): CHOLMOD factorisation of S^T S + delta I, delta = 1e-11 max diag(S^T S),
// and block inverse iteration (3 vectors, kept in the complement of the translations, Rayleigh-Ritz on
// |S x|^2 each step). Reasons: (1) we need the 1-3 smallest eigenpairs of a positive semidefinite matrix whose
// 3 exact zeros we know, and inverse iteration restricted to their complement converges at the rate
// (lambda_4 + delta) / (lambda_7 + delta) per step, i.e. in a handful of steps (noise-free lambda_4 = 0);
// (2) CHOLMOD factors A A^T + beta I directly from A = S^T (cholmod_factorize_p), with AMD ordering that
// finds the point-first elimination of the bundle-adjustment-like pattern, and its symbolic analysis can be
// cached while the pattern is unchanged (successive windows, the re-weighting iterations); (3) SPQR would avoid
// squaring the condition number but its rank-revealing tolerance must then separate the 3 exact zeros from
// the solution's near-zero, and the Q-less R factor has the same sparsity as L, so it buys nothing here.
// The squaring costs accuracy only as eps * sigma_max^2 / (sigma_5^2 - sigma_4^2) in the vector; the tests
// check agreement with the dense path to 1e-8.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rigrecon::refplane::internal {

struct ObservationBlock {
  int point = 0;  // index i in [0, n)
  int view = 0;   // index j in [0, m)
  Eigen::Matrix<double, 2, 3> A = Eigen::Matrix<double, 2, 3>::Zero();
};

struct NullSpaceProblem {
  int num_points = 0;  // n
  int num_views = 0;   // m
  std::vector<ObservationBlock> blocks;
  // Optional linear scale constraint c (3(n+m), orthogonal to the translations). When set, both paths return
  // argmin |S z|^2 subject to c^T z = const instead of the smallest singular vector: z ~ (S^T S + delta I)^-1 c,
  // delta = 1e-14 max diag(S^T S), projected onto the complement of the translations. No singular values are
  // computed then (smallest_singular_values stays empty).
  Eigen::VectorXd constraint;
  int num_unknowns() const { return 3 * (num_points + num_views); }
};

struct NullSpaceSolution {
  bool ok = false;
  std::string message;
  Eigen::VectorXd z;                       // 3(n+m), unit norm, orthogonal to the translations
  std::vector<double> smallest_singular_values;  // ascending; [0..2] the trivial zeros
  double largest_singular_value = 0;
  int iterations = 0;                      // sparse path only
};

// y = S x and y = S^T S x for a problem in block form.
Eigen::VectorXd MultiplyS(const NullSpaceProblem& problem, const Eigen::VectorXd& x);
Eigen::VectorXd MultiplySts(const NullSpaceProblem& problem, const Eigen::VectorXd& x);
// Removes the components along the translations t_x, t_y, t_z (columns of x).
void ProjectOutTranslations(int num_blocks3, Eigen::MatrixXd* x);

// Dense: `num_singular_values` smallest singular values are returned (at least 5).
NullSpaceSolution DenseNullSpace(const NullSpaceProblem& problem, int num_singular_values = 8);

// Sparse: CHOLMOD, cached symbolic analysis. Not thread-safe.
class SparseNullSpaceSolver {
 public:
  SparseNullSpaceSolver();
  ~SparseNullSpaceSolver();
  SparseNullSpaceSolver(const SparseNullSpaceSolver&) = delete;
  SparseNullSpaceSolver& operator=(const SparseNullSpaceSolver&) = delete;

  NullSpaceSolution Solve(const NullSpaceProblem& problem, int max_iterations, double tolerance, uint64_t seed = 1);
  int symbolic_analyses() const;  // how many times the pattern was analysed (for the cache test)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rigrecon::refplane::internal
