#include "refplane/refplane_null_space.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Core>
#include <cholmod.h>

#include "linalg/linalg.h"

namespace rigrecon::refplane::internal {

Eigen::VectorXd MultiplyS(const NullSpaceProblem& problem, const Eigen::VectorXd& x) {
  Eigen::VectorXd y(2 * problem.blocks.size());
  const int qoff = 3 * problem.num_points;
  for (size_t r = 0; r < problem.blocks.size(); ++r) {
    const ObservationBlock& b = problem.blocks[r];
    y.segment<2>(2 * r) = b.A * (x.segment<3>(3 * b.point) - x.segment<3>(qoff + 3 * b.view));
  }
  return y;
}

Eigen::VectorXd MultiplySts(const NullSpaceProblem& problem, const Eigen::VectorXd& x) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(problem.num_unknowns());
  const int qoff = 3 * problem.num_points;
  for (const ObservationBlock& b : problem.blocks) {
    const Eigen::Vector3d g = b.A.transpose() * (b.A * (x.segment<3>(3 * b.point) - x.segment<3>(qoff + 3 * b.view)));
    y.segment<3>(3 * b.point) += g;
    y.segment<3>(qoff + 3 * b.view) -= g;
  }
  return y;
}

void ProjectOutTranslations(int num_blocks3, Eigen::MatrixXd* x) {
  for (int col = 0; col < x->cols(); ++col) {
    for (int c = 0; c < 3; ++c) {
      double mean = 0;
      for (int k = 0; k < num_blocks3; ++k) mean += (*x)(3 * k + c, col);
      mean /= num_blocks3;
      for (int k = 0; k < num_blocks3; ++k) (*x)(3 * k + c, col) -= mean;
    }
  }
}

namespace {

constexpr double kConstraintShift = 1e-14;

Eigen::MatrixXd DenseS(const NullSpaceProblem& problem) {
  const int qoff = 3 * problem.num_points;
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(2 * problem.blocks.size(), problem.num_unknowns());
  for (size_t r = 0; r < problem.blocks.size(); ++r) {
    const ObservationBlock& b = problem.blocks[r];
    s.block<2, 3>(2 * r, 3 * b.point) = b.A;
    s.block<2, 3>(2 * r, qoff + 3 * b.view) = -b.A;
  }
  return s;
}

// Orthonormalises the columns of x (thin Householder QR).
void Orthonormalize(Eigen::MatrixXd* x) {
  *x = linalg::HouseholderQ(*x);
}

}  // namespace

NullSpaceSolution DenseNullSpace(const NullSpaceProblem& problem, int num_singular_values) {
  NullSpaceSolution out;
  const int n_unknowns = problem.num_unknowns();
  const int nb = problem.num_points + problem.num_views;
  if (n_unknowns < 6 || problem.blocks.empty()) {
    out.message = "empty problem";
    return out;
  }
  const Eigen::MatrixXd s = DenseS(problem);
  if (problem.constraint.size() == n_unknowns) {
    // Same regularised system as the sparse path: (S^T S + delta I) z = c.
    Eigen::MatrixXd sts = s.transpose() * s;
    const double delta = kConstraintShift * sts.diagonal().maxCoeff();
    sts.diagonal().array() += delta;
    Eigen::MatrixXd z = linalg::SolveLdlt(sts, problem.constraint);
    ProjectOutTranslations(nb, &z);
    out.z = z.col(0).normalized();
    out.ok = out.z.allFinite();
    if (!out.ok) out.message = "constrained solve failed";
    return out;
  }
  // Right singular vectors of S (n_unknowns of them, singular values padded with zeros when S has fewer rows),
  // by Jacobi SVD. Not Eigen 3.4's BDCSVD: it read out of bounds (BDCSVD::perturbCol0, found by ASan) on a
  // nearly exactly rank-deficient S. Not the eigen-decomposition of S^T S either: it resolves singular values
  // only down to ~1e-8 sigma_1, so sigma_5 / sigma_4 (docs/math.md §B.6) of a noise-free near-critical band came out ~1.
  Eigen::VectorXd sv = Eigen::VectorXd::Zero(n_unknowns);  // descending
  linalg::Svd svd = linalg::JacobiSvd(s, Eigen::ComputeFullV);
  sv.head(svd.singular_values.size()) = svd.singular_values;
  const Eigen::MatrixXd v = std::move(svd.V);
  std::vector<int> order(n_unknowns);                      // order[k]: column of the k-th smallest
  for (int k = 0; k < n_unknowns; ++k) order[k] = n_unknowns - 1 - k;  // SVD sorts descending
  out.largest_singular_value = sv[0];
  const int ns = std::min(std::max(num_singular_values, 5), n_unknowns);
  for (int k = 0; k < ns; ++k) out.smallest_singular_values.push_back(sv[order[k]]);
  // Four smallest right singular vectors, projected onto the complement of the translations (B.3).
  Eigen::MatrixXd v4(n_unknowns, 4);
  for (int k = 0; k < 4; ++k) v4.col(k) = v.col(order[k]);
  ProjectOutTranslations(nb, &v4);
  out.z = linalg::JacobiSvd(v4, Eigen::ComputeThinU).U.col(0);
  // Trivial singular values: exactly zero in exact arithmetic; report the computed ones.
  out.ok = std::isfinite(out.z.norm()) && out.z.norm() > 0.5;
  if (!out.ok) out.message = "dense SVD failed";
  return out;
}

// ----------------------------------------------------------------------------------------------------------
// Sparse path.

struct SparseNullSpaceSolver::Impl {
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  std::vector<int> pattern_key;  // n, m, then (point, view) of each block: equal key = equal pattern of S
  int analyses = 0;

  Impl() {
    cholmod_start(&common);
    common.print = 0;
    common.supernodal = CHOLMOD_AUTO;
  }
  ~Impl() {
    if (factor != nullptr) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

SparseNullSpaceSolver::SparseNullSpaceSolver() : impl_(std::make_unique<Impl>()) {}
SparseNullSpaceSolver::~SparseNullSpaceSolver() = default;
int SparseNullSpaceSolver::symbolic_analyses() const { return impl_->analyses; }

namespace {

// RAII for the CHOLMOD objects created per solve.
struct SparseHolder {
  cholmod_sparse* m = nullptr;
  cholmod_common* c = nullptr;
  ~SparseHolder() {
    if (m != nullptr) cholmod_free_sparse(&m, c);
  }
};
struct DenseHolder {
  cholmod_dense* m = nullptr;
  cholmod_common* c = nullptr;
  ~DenseHolder() {
    if (m != nullptr) cholmod_free_dense(&m, c);
  }
};

}  // namespace

NullSpaceSolution SparseNullSpaceSolver::Solve(const NullSpaceProblem& problem, int max_iterations, double tolerance,
                                               uint64_t seed) {
  NullSpaceSolution out;
  cholmod_common* c = &impl_->common;
  const int n_unknowns = problem.num_unknowns();
  const int nb = problem.num_points + problem.num_views;
  const int nrows = 2 * static_cast<int>(problem.blocks.size());
  if (n_unknowns < 6 || problem.blocks.empty()) {
    out.message = "empty problem";
    return out;
  }
  // A = S^T (n_unknowns x nrows), CSC: column r of A is row r of S; 6 non-zeros, row indices ascending
  // (point columns precede centre columns).
  SparseHolder a{cholmod_allocate_sparse(n_unknowns, nrows, 6 * static_cast<size_t>(nrows), 1, 1, 0, CHOLMOD_REAL, c), c};
  if (a.m == nullptr) {
    out.message = "cholmod_allocate_sparse failed";
    return out;
  }
  auto* ap = static_cast<int*>(a.m->p);
  auto* ai = static_cast<int*>(a.m->i);
  auto* ax = static_cast<double*>(a.m->x);
  const int qoff = 3 * problem.num_points;
  double max_diag = 0;
  {
    Eigen::VectorXd diag = Eigen::VectorXd::Zero(n_unknowns);
    int nz = 0;
    for (size_t b = 0; b < problem.blocks.size(); ++b) {
      const ObservationBlock& blk = problem.blocks[b];
      for (int r = 0; r < 2; ++r) {
        ap[2 * b + r] = nz;
        for (int k = 0; k < 3; ++k) {
          ai[nz] = 3 * blk.point + k;
          ax[nz++] = blk.A(r, k);
          diag[3 * blk.point + k] += blk.A(r, k) * blk.A(r, k);
        }
        for (int k = 0; k < 3; ++k) {
          ai[nz] = qoff + 3 * blk.view + k;
          ax[nz++] = -blk.A(r, k);
          diag[qoff + 3 * blk.view + k] += blk.A(r, k) * blk.A(r, k);
        }
      }
    }
    ap[nrows] = nz;
    max_diag = diag.maxCoeff();
  }
  if (!(max_diag > 0) || !std::isfinite(max_diag)) {
    out.message = "S is zero or not finite";
    return out;
  }

  // Symbolic analysis, cached while the pattern is unchanged.
  std::vector<int> key;
  key.reserve(2 + 2 * problem.blocks.size());
  key.push_back(problem.num_points);
  key.push_back(problem.num_views);
  for (const ObservationBlock& blk : problem.blocks) {
    key.push_back(blk.point);
    key.push_back(blk.view);
  }
  if (impl_->factor == nullptr || key != impl_->pattern_key) {
    if (impl_->factor != nullptr) cholmod_free_factor(&impl_->factor, c);
    impl_->factor = cholmod_analyze(a.m, c);  // analyses A A^T = S^T S
    impl_->pattern_key.clear();
    if (impl_->factor == nullptr || c->status < CHOLMOD_OK) {
      out.message = "cholmod_analyze failed (status " + std::to_string(c->status) + ")";
      if (impl_->factor != nullptr) cholmod_free_factor(&impl_->factor, c);
      return out;
    }
    impl_->pattern_key = std::move(key);
    ++impl_->analyses;
  }
  const double delta = (problem.constraint.size() == n_unknowns ? kConstraintShift : 1e-11) * max_diag;
  double beta[2] = {delta, 0};
  if (!cholmod_factorize_p(a.m, beta, nullptr, 0, impl_->factor, c) || c->status != CHOLMOD_OK) {
    out.message = "cholmod_factorize_p failed (status " + std::to_string(c->status) + ")";
    cholmod_free_factor(&impl_->factor, c);
    impl_->pattern_key.clear();
    return out;
  }

  if (problem.constraint.size() == n_unknowns) {
    DenseHolder rhs{cholmod_allocate_dense(n_unknowns, 1, n_unknowns, CHOLMOD_REAL, c), c};
    if (rhs.m == nullptr) {
      out.message = "cholmod_allocate_dense failed";
      return out;
    }
    Eigen::Map<Eigen::VectorXd>(static_cast<double*>(rhs.m->x), n_unknowns) = problem.constraint;
    DenseHolder sol{cholmod_solve(CHOLMOD_A, impl_->factor, rhs.m, c), c};
    if (sol.m == nullptr) {
      out.message = "cholmod_solve failed";
      return out;
    }
    Eigen::MatrixXd z = Eigen::Map<Eigen::VectorXd>(static_cast<double*>(sol.m->x), n_unknowns);
    ProjectOutTranslations(nb, &z);
    out.z = z.col(0).normalized();
    out.ok = out.z.allFinite();
    if (!out.ok) out.message = "constrained solve failed";
    return out;
  }
  // Block inverse iteration in the complement of the translations.
  constexpr int kBlock = 3;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  Eigen::MatrixXd x(n_unknowns, kBlock);
  for (int r = 0; r < n_unknowns; ++r)
    for (int k = 0; k < kBlock; ++k) x(r, k) = gauss(rng);
  ProjectOutTranslations(nb, &x);
  Orthonormalize(&x);
  DenseHolder rhs{cholmod_allocate_dense(n_unknowns, kBlock, n_unknowns, CHOLMOD_REAL, c), c};
  if (rhs.m == nullptr) {
    out.message = "cholmod_allocate_dense failed";
    return out;
  }
  Eigen::VectorXd ritz = Eigen::VectorXd::Zero(kBlock), ritz_old = Eigen::VectorXd::Constant(kBlock, -1);
  Eigen::VectorXd x1_old = Eigen::VectorXd::Zero(n_unknowns);
  int it = 0;
  bool converged = false;
  for (it = 1; it <= max_iterations; ++it) {
    Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(rhs.m->x), n_unknowns, kBlock) = x;
    DenseHolder sol{cholmod_solve(CHOLMOD_A, impl_->factor, rhs.m, c), c};
    if (sol.m == nullptr) {
      out.message = "cholmod_solve failed";
      return out;
    }
    x = Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(sol.m->x), n_unknowns, kBlock);
    ProjectOutTranslations(nb, &x);
    Orthonormalize(&x);
    // Rayleigh-Ritz with |S x|^2 (computed from S, not from the factor: accurate to eps |S|^2).
    Eigen::MatrixXd sx(nrows, kBlock);
    for (int k = 0; k < kBlock; ++k) sx.col(k) = MultiplyS(problem, x.col(k));
    const linalg::SymmetricEigen eig = linalg::SymmetricEig(sx.transpose() * sx);
    x = x * eig.vectors;  // ascending
    ritz = eig.values.cwiseMax(0.0);
    Eigen::VectorXd x1 = x.col(0);
    if (x1.dot(x1_old) < 0) x1 = -x1;
    const double dvec = (x1 - x1_old).norm();
    const double dval = ((ritz - ritz_old).cwiseAbs().array() / (ritz.array() + tolerance * max_diag)).maxCoeff();
    x1_old = x1;
    ritz_old = ritz;
    if (dvec < tolerance * 100 && dval < 1e-6) {
      converged = true;
      break;
    }
  }
  out.iterations = std::min(it, max_iterations);
  // sigma_max by a few power iterations on S^T S.
  {
    Eigen::VectorXd v = Eigen::VectorXd::Ones(n_unknowns);
    for (int k = 0; k < n_unknowns; k += 7) v[k] = -1;
    Eigen::MatrixXd vm = v;
    ProjectOutTranslations(nb, &vm);
    v = vm.col(0).normalized();
    double lam = max_diag;
    for (int k = 0; k < 30; ++k) {
      Eigen::VectorXd w = MultiplySts(problem, v);
      lam = std::max(lam, v.dot(w));
      const double nw = w.norm();
      if (!(nw > 0)) break;
      v = w / nw;
    }
    out.largest_singular_value = std::sqrt(lam);
  }
  out.z = x.col(0);
  out.smallest_singular_values = {0.0, 0.0, 0.0};
  for (int k = 0; k < kBlock; ++k) out.smallest_singular_values.push_back(std::sqrt(ritz[k]));
  out.ok = std::isfinite(out.z.norm());
  if (!converged) out.message = "inverse iteration did not converge in " + std::to_string(max_iterations) + " steps";
  if (!out.ok) out.message = "inverse iteration produced non-finite values";
  return out;
}

}  // namespace rigrecon::refplane::internal
