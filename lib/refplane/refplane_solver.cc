#include "refplane/refplane_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include <Eigen/Dense>

#include "common/check.h"
#include "refplane/refplane_geometry.h"
#include "refplane/refplane_null_space.h"
#include "refplane/refplane_solver_steps.h"

namespace rigrecon::refplane {

void RefPlaneOptions::Check() const {
  auto fail = [](const std::string& m) { throw InputError("RefPlaneOptions: " + m); };
  if (dense_max_unknowns < 0) fail("dense_max_unknowns must be >= 0");
  if (!(metric_reference_side > 0)) fail("metric_reference_side must be > 0");
  if (reweight_max_iterations < 0) fail("reweight_max_iterations must be >= 0");
  if (!(reweight_tolerance >= 0)) fail("reweight_tolerance must be >= 0");
  if (!(near_plane_threshold >= 0 && near_plane_threshold <= 1)) fail("near_plane_threshold must be in [0, 1]");
  if (near_plane_count < 0) fail("near_plane_count must be >= 0");
  if (!(near_plane_candidate_dis >= 0 && near_plane_candidate_dis <= 1)) fail("near_plane_candidate_dis must be in [0, 1]");
  if (near_plane_max_excluded < 0) fail("near_plane_max_excluded must be >= 0");
  if (!(near_plane_min_improvement >= 0 && near_plane_min_improvement < 1)) fail("near_plane_min_improvement must be in [0, 1)");
  if (parallax_max_views < 2) fail("parallax_max_views must be >= 2");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) fail("rank_tolerance must be in (0, 1)");
  if (!(min_singular_value_ratio >= 0)) fail("min_singular_value_ratio must be >= 0");
  if (!(pixel_sigma >= 0) || !std::isfinite(pixel_sigma)) fail("pixel_sigma must be >= 0 (0: from the residuals)");
  if (!(max_predicted_error > 0)) fail("max_predicted_error must be > 0");
  if (!(reference_collinearity_tolerance >= 0)) fail("reference_collinearity_tolerance must be >= 0");
  if (sparse_max_iterations < 1) fail("sparse_max_iterations must be >= 1");
  if (!(sparse_tolerance > 0)) fail("sparse_tolerance must be > 0");
}

namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Number of singular values at roundoff level relative to sigma_max (3 trivial ones at least).
int NullDimension(const internal::NullSpaceSolution& ns, double tol) {
  int d = 0;
  for (double s : ns.smallest_singular_values) d += s <= tol * ns.largest_singular_value ? 1 : 0;
  return std::max(d, 3);
}

Eigen::Vector3d Project(const Eigen::Matrix3d& h, const Eigen::Vector4d& x, const Eigen::Vector3d& q) {
  return h * (x.head<3>() - x[3] * q);
}

// skip: points left out of the RMS (metric mode: the reference points, which are in S there).
double EstimateRms(const Problem& pb, const Estimate& e, std::vector<double>* per_view = nullptr,
                   const std::vector<bool>* skip = nullptr) {
  double sum = 0;
  int cnt = 0;
  if (per_view != nullptr) per_view->assign(pb.views.size(), 0.0);
  for (size_t j = 0; j < pb.views.size(); ++j) {
    double vs = 0;
    int vc = 0;
    for (const Obs& o : pb.views[j].obs) {
      if (skip != nullptr && (*skip)[o.point]) continue;
      ++vc;
      const Eigen::Vector3d y = Project(pb.views[j].H, e.X[o.point], e.Q[j]);
      const double d2 = (Dehomogenize(y) - o.px).squaredNorm();
      vs += std::isfinite(d2) ? d2 : 1e300;
    }
    sum += vs;
    cnt += vc;
    if (per_view != nullptr && vc > 0) (*per_view)[j] = std::sqrt(vs / vc);
  }
  return cnt > 0 ? std::sqrt(sum / cnt) : 0.0;
}

class Core {
 public:
  Core(const RefPlaneOptions& o, internal::SparseNullSpaceSolver* sparse, const Problem& pb)
      : opt_(o), sparse_(sparse), pb_(pb) {}

  SolverPath PathFor(int n_unknowns) const {
    if (opt_.path != SolverPath::kAuto) return opt_.path;
    return n_unknowns <= opt_.dense_max_unknowns ? SolverPath::kDense : SolverPath::kSparse;
  }

  internal::NullSpaceSolution NullSpace(const internal::NullSpaceProblem& p, SolverPath path) const {
    if (path == SolverPath::kDense) return internal::DenseNullSpace(p);
    return sparse_->Solve(p, opt_.sparse_max_iterations, opt_.sparse_tolerance);
  }

  // Generic rank test (Sec 5): random points and centres, same visibility; returns (rank, dofs).
  std::pair<int, int> VisibilityRank() const {
    std::mt19937_64 rng(opt_.visibility_seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const int n = static_cast<int>(pb_.point_ids.size()), m = static_cast<int>(pb_.views.size());
    std::vector<Eigen::Vector3d> p(n), q(m);
    for (auto& v : p) v = Eigen::Vector3d(u(rng), u(rng), u(rng));
    for (auto& v : q) v = Eigen::Vector3d(u(rng), u(rng), u(rng) + 3.0);
    internal::NullSpaceProblem np;
    np.num_points = n;
    np.num_views = m;
    for (int j = 0; j < m; ++j) {
      for (const Obs& o : pb_.views[j].obs) {
        np.blocks.push_back({o.point, j, RayComplementRows((p[o.point] - q[j]).normalized())});
      }
    }
    const int nu = np.num_unknowns();
    const internal::NullSpaceSolution ns = NullSpace(np, PathFor(nu));
    int zeros = 0;
    for (double s : ns.smallest_singular_values) zeros += s <= opt_.rank_tolerance * ns.largest_singular_value ? 1 : 0;
    // Sparse: 3 trivial + 3 computed; all computed zero means "at least".
    return {nu - std::max(zeros, 3), nu - 4};
  }

  // One estimate with the given excluded points. reweight: run the kReprojection iterations.
  Estimate Solve(const std::vector<bool>& excluded, const std::vector<double>& dis, bool reweight) const {
    Estimate e;
    const int n_all = static_cast<int>(pb_.point_ids.size());
    const int m = static_cast<int>(pb_.views.size());
    e.used.assign(n_all, false);
    std::vector<int> compact(n_all, -1);
    int n = 0;
    for (int i = 0; i < n_all; ++i) {
      if (!excluded[i]) {
        compact[i] = n++;
        e.used[i] = true;
      }
    }
    // B of Eq 26 (B.6): mean of the per-view Hartley similarities of the dehomogenised p', each / |.|_F.
    Eigen::Matrix3d b = Eigen::Matrix3d::Identity();
    if (opt_.use_basis_normalization) {
      Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
      int views_used = 0;
      for (const PreparedView& v : pb_.views) {
        std::vector<Eigen::Vector2d> pts;
        for (const Obs& o : v.obs)
          if (compact[o.point] >= 0 && std::abs(o.ray[2]) > 1e-12) pts.push_back(Dehomogenize(o.ray));
        if (pts.size() < 2) continue;
        const Eigen::Matrix3d bj = HartleyNormalization(pts);
        sum += bj / bj.norm();
        ++views_used;
      }
      if (views_used > 0 && std::abs(sum.determinant()) > 1e-300) b = sum / views_used;
    }
    const Eigen::Matrix3d binv = b.inverse();

    internal::NullSpaceProblem np;
    np.num_points = n;
    np.num_views = m;
    for (int j = 0; j < m; ++j) {
      for (const Obs& o : pb_.views[j].obs) {
        if (compact[o.point] < 0) continue;
        const double s = opt_.use_parallax_scales ? dis[o.point] : 1.0;
        np.blocks.push_back({compact[o.point], j, s * RayComplementRows((b * o.ray).normalized())});
      }
    }
    e.path = PathFor(np.num_unknowns());
    e.ns = NullSpace(np, e.path);
    if (!e.ns.ok) {
      e.message = e.ns.message;
      return e;
    }
    Extract(compact, binv, &e);
    e.rms_unit_rays = e.rms;
    e.ns_unit = e.ns;
    // No re-weighting from an estimate that is not determined (null space > 4): its depths are meaningless.
    if (!reweight || opt_.weighting == Weighting::kUnitRays || NullDimension(e.ns, opt_.rank_tolerance) > 4) {
      e.ok = true;
      return e;
    }
    // Re-weighting (header): rows (1/y3) [1 0 -u; 0 1 -v] H_j, y = H_j (P_i - Q_j) of the previous estimate.
    double prev = e.rms;
    Estimate cur = e;
    for (int it = 0; it < opt_.reweight_max_iterations; ++it) {
      std::vector<double> depth;
      for (int j = 0; j < m; ++j)
        for (const Obs& o : pb_.views[j].obs)
          if (compact[o.point] >= 0) depth.push_back(std::abs(Project(pb_.views[j].H, cur.X[o.point], cur.Q[j])[2]));
      std::vector<double> sorted = depth;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      const double floor = 1e-6 * sorted[sorted.size() / 2];
      internal::NullSpaceProblem rp;
      rp.num_points = n;
      rp.num_views = m;
      size_t k = 0;
      // Depth normalisation (departure, measured in bench/RESULTS.md): minimise the re-weighted cost subject to
      // sum_ij w_ij y3_ij(z) = #obs (the depths the weights assume keep their scale), a linear constraint
      // c^T z, instead of |z| = 1: the eigenvector minimises |S z|^2 / |z|^2 and so prefers solutions of large
      // norm. c = sum_ij w_ij (h3_j at P_i, -h3_j at Q_j), h3_j = third row of H_j; c is orthogonal to the
      // translations.
      if (opt_.reweight_depth_constraint) rp.constraint = Eigen::VectorXd::Zero(3 * (n + m));
      for (int j = 0; j < m; ++j) {
        for (const Obs& o : pb_.views[j].obs) {
          if (compact[o.point] < 0) continue;
          const double y3 = Project(pb_.views[j].H, cur.X[o.point], cur.Q[j])[2];
          const double w = (y3 < 0 ? -1.0 : 1.0) / std::max(depth[k++], floor);
          Eigen::Matrix<double, 2, 3> jac;
          jac << 1, 0, -o.px.x(), 0, 1, -o.px.y();
          if (opt_.weighting == Weighting::kWhitened) {
            // r = [p']_x d, dr = -[d]_x H^-1 (dx, 0): C = [d]_x H^-1 diag(1,1,0) H^-T [d]_x^T (rank 2). Rows:
            // the two non-null eigen-directions of C scaled by 1/sqrt(eigenvalue), times [p']_x.
            const Eigen::Vector3d d = cur.X[o.point].head<3>() - cur.X[o.point][3] * cur.Q[j];
            Eigen::Matrix3d dx;
            dx << 0, -d.z(), d.y(), d.z(), 0, -d.x(), -d.y(), d.x(), 0;
            const Eigen::Vector3d p = pb_.views[j].Hinv * o.px.homogeneous();
            Eigen::Matrix3d px;
            px << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
            const Eigen::Matrix<double, 3, 2> g = dx * pb_.views[j].Hinv.leftCols<2>();
            Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(g * g.transpose());
            Eigen::Matrix<double, 2, 3> rows;
            for (int r = 0; r < 2; ++r)
              rows.row(r) = eig.eigenvectors().col(r + 1).transpose() / std::sqrt(std::max(eig.eigenvalues()[r + 1], 1e-300));
            rp.blocks.push_back({compact[o.point], j, (y3 < 0 ? -1.0 : 1.0) * rows * px});
          } else {
            // o.W: the observation's whitening (docs/math.md §B.13; identity without a lens model).
            rp.blocks.push_back({compact[o.point], j, w * o.W * jac * pb_.views[j].H});
          }
          if (opt_.reweight_depth_constraint) {
            const Eigen::Vector3d h3 = w * pb_.views[j].H.row(2).transpose();
            rp.constraint.segment<3>(3 * compact[o.point]) += h3;
            rp.constraint.segment<3>(3 * n + 3 * j) -= h3;
          }
        }
      }
      Estimate trial = cur;
      trial.ns = NullSpace(rp, e.path);
      if (!trial.ns.ok) break;
      Extract(compact, Eigen::Matrix3d::Identity(), &trial);
      trial.reweights = it + 1;
      // The fixed-point iteration is not monotone: iterate from the latest estimate, keep the best one.
      const double change = std::abs(prev - trial.rms) / std::max(prev, 1e-300);
      prev = trial.rms;
      cur = std::move(trial);
      if (cur.rms < e.rms) e = cur;
      if (change < opt_.reweight_tolerance) break;
    }
    e.ok = true;
    return e;
  }

  // Noise-aware conditioning (docs/math.md §B.11) of an estimate: the pixel Jacobian J (2N x 3(n+m)) of the
  // points in S, rows (1/y3) [1 0 -y1/y3; 0 1 -y2/y3] H_j at y = H_j (P_i - Q_j), has 4 exact zeros (the
  // translations and the scale z itself); a pixel error e moves the solution by dz = -J^+ e, whose component
  // along the k-th right singular vector has std sigma / s_k. Returns s_5, s_6, ... times |z| (z centred),
  // i.e. px per unit relative change; empty when the Jacobian could not be factorised.
  std::vector<double> RelativeJacobianSingularValues(const Estimate& e) const {
    const int n_all = static_cast<int>(pb_.point_ids.size());
    const int m = static_cast<int>(pb_.views.size());
    std::vector<int> compact(n_all, -1);
    int n = 0;
    for (int i = 0; i < n_all; ++i)
      if (e.used[i]) compact[i] = n++;
    internal::NullSpaceProblem jp;
    jp.num_points = n;
    jp.num_views = m;
    Eigen::VectorXd z(3 * (n + m));
    for (int i = 0; i < n_all; ++i)
      if (compact[i] >= 0) z.segment<3>(3 * compact[i]) = e.X[i].head<3>() / e.X[i][3];
    for (int j = 0; j < m; ++j) z.segment<3>(3 * n + 3 * j) = e.Q[j];
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k = 0; k < n + m; ++k) mean += z.segment<3>(3 * k) / (n + m);
    for (int k = 0; k < n + m; ++k) z.segment<3>(3 * k) -= mean;
    for (int j = 0; j < m; ++j) {
      for (const Obs& o : pb_.views[j].obs) {
        if (compact[o.point] < 0) continue;
        const Eigen::Vector3d y = pb_.views[j].H * (z.segment<3>(3 * compact[o.point]) - z.segment<3>(3 * n + 3 * j));
        if (!(std::abs(y[2]) > 0)) return {};
        Eigen::Matrix<double, 2, 3> jac;
        jac << 1, 0, -y[0] / y[2], 0, 1, -y[1] / y[2];
        jp.blocks.push_back({compact[o.point], j, jac * pb_.views[j].H / y[2]});
      }
    }
    const internal::NullSpaceSolution ns = NullSpace(jp, PathFor(jp.num_unknowns()));
    if (!ns.ok || ns.smallest_singular_values.size() < 5) return {};
    std::vector<double> out;
    for (size_t k = 4; k < ns.smallest_singular_values.size(); ++k)
      out.push_back(ns.smallest_singular_values[k] * z.norm());
    return out;
  }

 private:
  // Points and centres from the null vector (undoing B), sign, excluded points, RMS.
  void Extract(const std::vector<int>& compact, const Eigen::Matrix3d& binv, Estimate* e) const {
    const int n_all = static_cast<int>(pb_.point_ids.size());
    const int m = static_cast<int>(pb_.views.size());
    const int n = e->ns.z.size() / 3 - m;
    e->X.assign(n_all, Eigen::Vector4d::Zero());
    e->Q.assign(m, Eigen::Vector3d::Zero());
    for (int j = 0; j < m; ++j) e->Q[j] = binv * e->ns.z.segment<3>(3 * n + 3 * j);
    for (int i = 0; i < n_all; ++i)
      if (compact[i] >= 0) e->X[i] << binv * e->ns.z.segment<3>(3 * compact[i]), 1.0;
    // Sign of the null vector: rays pointing at their points, sum p' . (P - Q) > 0 (B.7).
    double s = 0;
    for (int j = 0; j < m; ++j)
      for (const Obs& o : pb_.views[j].obs)
        if (compact[o.point] >= 0) s += o.ray.dot(e->X[o.point].head<3>() - e->Q[j]);
    if (s < 0) {
      for (auto& q : e->Q) q = -q;
      for (int i = 0; i < n_all; ++i)
        if (compact[i] >= 0) e->X[i].head<3>() = -e->X[i].head<3>();
    }
    // Excluded points (B.5): Eq 17 or triangulation with the recovered centres.
    for (int i = 0; i < n_all; ++i) {
      if (compact[i] >= 0) continue;
      const auto& po = pb_.point_obs[i];
      if (opt_.metric) {
        // Metric mode: the "plane" is the plane at infinity, a near-plane point is a far one; it is finite.
        // Least-squares intersection of its rays: sum (I - d d^T) X = sum (I - d d^T) Q_j (d unit rays).
        Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
        Eigen::Vector3d b = Eigen::Vector3d::Zero();
        for (const auto& [j, k] : po) {
          const Eigen::Vector3d& d = pb_.views[j].obs[k].ray;
          const Eigen::Matrix3d proj = Eigen::Matrix3d::Identity() - d * d.transpose();
          a += proj;
          b += proj * e->Q[j];
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a);
        if (eig.eigenvalues()[0] > 1e-12 * eig.eigenvalues()[2]) {
          e->X[i] << a.ldlt().solve(b), 1.0;
          continue;
        }
      }
      if (opt_.off_plane == OffPlaneReconstruction::kEq17) {
        Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
        for (const auto& [j, k] : po) c += pb_.views[j].obs[k].ray * pb_.views[j].obs[k].ray.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
        Eigen::Vector3d d = eig.eigenvectors().col(2);
        double sg = 0;
        for (const auto& [j, k] : po) sg += d.dot(pb_.views[j].obs[k].ray);
        if (sg < 0) d = -d;
        e->X[i] << d, 0.0;
      } else {
        Eigen::MatrixXd a(2 * po.size(), 4);
        for (size_t r = 0; r < po.size(); ++r) {
          const auto& [j, k] = po[r];
          const Eigen::Matrix<double, 2, 3> rows = RayComplementRows(pb_.views[j].obs[k].ray);
          a.block<2, 3>(2 * r, 0) = rows;
          a.block<2, 1>(2 * r, 3) = -rows * e->Q[j];
        }
        Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
        Eigen::Vector4d x = svd.matrixV().col(3);
        if (std::abs(x[3]) > 1e-9 * x.head<3>().norm() * std::max(1.0, 1.0)) {
          x /= x[3];
        } else {
          x[3] = 0;
          double sg = 0;
          for (const auto& [j, k] : po) sg += x.head<3>().dot(pb_.views[j].obs[k].ray);
          if (sg < 0) x = -x;
        }
        e->X[i] = x;
      }
    }
    e->rms = EstimateRms(pb_, *e);
  }

  const RefPlaneOptions& opt_;
  internal::SparseNullSpaceSolver* sparse_;
  const Problem& pb_;
};

// Theorem 1/3 cases (B.10) recognised in the data; empty when none is recognised.
std::string DescribeCritical(const Problem& pb, const std::vector<View>& views, const std::vector<double>& par) {
  std::ostringstream out;
  constexpr double kTol = 1e-7;
  // (c) all points of a view on one line through its centre: its rays are parallel.
  for (const PreparedView& v : pb.views) {
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (const Obs& o : v.obs) c += o.ray * o.ray.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    if (eig.eigenvalues()[1] <= kTol * eig.eigenvalues()[2]) {
      out << "all points of view " << v.input << " (" << views[v.input].camera << ") lie on one line through its "
          << "centre (Thm 3 c); ";
    }
  }
  // (b) all centres on one line through a point: its rays are parallel in every view.
  for (size_t i = 0; i < pb.point_ids.size(); ++i) {
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (const auto& [j, k] : pb.point_obs[i]) c += pb.views[j].obs[k].ray * pb.views[j].obs[k].ray.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    if (eig.eigenvalues()[1] <= kTol * eig.eigenvalues()[2]) {
      out << "all centres seeing point " << pb.point_ids[i] << " lie on one line through it (Thm 3 b); ";
    }
  }
  // (a) points and centres in one plane: all rays P_i - Q_j span only 2 dimensions.
  {
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (const PreparedView& v : pb.views)
      for (const Obs& o : v.obs) c += o.ray * o.ray.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    if (eig.eigenvalues()[0] <= kTol * kTol * eig.eigenvalues()[2]) {
      out << "all points and camera centres lie in one plane (Thm 1 / Thm 3 a); ";
    }
  }
  // Points on the reference plane add a null vector each (Eq 18).
  const double maxpar = par.empty() ? 0.0 : *std::max_element(par.begin(), par.end());
  for (size_t i = 0; i < par.size(); ++i) {
    if (par[i] <= 1e-9 * std::max(maxpar, 1e-300))
      out << "point " << pb.point_ids[i] << " has no parallax (on the reference plane, Eq 18); ";
  }
  std::string s = out.str();
  if (s.size() >= 2) s.resize(s.size() - 2);
  return s;
}

}  // namespace

// ---- The steps (refplane_solver_steps.h) ----------------------------------------------------------------------

PreparedViews PrepareViews(const std::vector<View>& views, const std::array<std::string, 4>& reference,
                           const RefPlaneOptions& options) {
  PreparedViews out;
  auto fail = [&](Status st, std::string msg) {
    out.status = st;
    out.message = std::move(msg);
    return out;
  };
  const std::set<std::string> ref_set(reference.begin(), reference.end());
  if (!options.metric && ref_set.size() != 4) return fail(Status::kMissingReference, "the four reference ids must differ");
  for (size_t vi = 0; vi < views.size(); ++vi) {
    const View& v = views[vi];
    PreparedView pv;
    pv.input = static_cast<int>(vi);
    bool finite = true;
    for (const auto& [id, x] : v.points) finite = finite && x.allFinite();
    if (!finite) {
      out.dropped_views.push_back(pv.input);
      continue;
    }
    if (options.metric) {
      if (!v.K || !v.R_camera_world) {
        if (options.missing_reference == MissingReferencePolicy::kFail)
          return fail(Status::kMissingReference, "metric mode: view " + std::to_string(vi) + " has no K or R");
        out.dropped_views.push_back(pv.input);
        continue;
      }
      pv.H = *v.K * *v.R_camera_world;
      if (!(std::abs(pv.H.determinant()) > 0) || !pv.H.allFinite())
        return fail(Status::kDegenerateReference, "metric mode: view " + std::to_string(vi) + " has a singular K R");
    } else {
      std::array<Eigen::Vector2d, 4> x;
      bool all = true;
      for (int k = 0; k < 4; ++k) {
        auto it = v.points.find(reference[k]);
        if (it == v.points.end()) {
          all = false;
          break;
        }
        x[k] = it->second;
      }
      if (!all) {
        if (options.missing_reference == MissingReferencePolicy::kFail)
          return fail(Status::kMissingReference, "view " + std::to_string(vi) + " (" + v.camera +
                                                       ") does not see all four reference points");
        out.dropped_views.push_back(pv.input);
        continue;
      }
      const auto h = BasisHomography(x, options.reference_collinearity_tolerance);
      if (!h) {
        return fail(Status::kDegenerateReference, "view " + std::to_string(vi) + " (" + v.camera +
                                                        "): three reference points are collinear");
      }
      pv.H = *h;
    }
    pv.Hinv = pv.H.inverse();
    pv.whitening = v.whitening;
    std::vector<std::pair<std::string, Eigen::Vector2d>> pts;
    for (const auto& [id, x] : v.points) {
      if (!options.metric && ref_set.count(id)) continue;
      pts.emplace_back(id, x);
    }
    out.views.push_back(std::move(pv));
    out.points.push_back(std::move(pts));
  }
  if (out.views.size() < 2) {
    return fail(Status::kTooFewViews, std::to_string(out.views.size()) + " view(s) with a usable reference, need 2");
  }
  return out;
}

BuiltProblem BuildProblem(const PreparedViews& prepared, const RefPlaneOptions& options) {
  BuiltProblem out;
  auto fail = [&](Status st, std::string msg) {
    out.status = st;
    out.message = std::move(msg);
    return out;
  };
  std::map<std::string, int> point_index;
  std::vector<bool> view_alive(prepared.views.size(), true);
  std::map<std::string, int> views_per_point;
  std::set<std::string> dead_points;
  for (bool changed = true; changed;) {
    changed = false;
    views_per_point.clear();
    for (size_t j = 0; j < prepared.points.size(); ++j)
      if (view_alive[j])
        for (const auto& [id, x] : prepared.points[j])
          if (!dead_points.count(id)) ++views_per_point[id];
    if (!options.prune_underconstrained) break;
    for (const auto& [id, c] : views_per_point) {
      if (c < 2) {
        dead_points.insert(id);
        changed = true;
      }
    }
    for (size_t j = 0; j < prepared.points.size(); ++j) {
      if (!view_alive[j]) continue;
      int c = 0;
      for (const auto& [id, x] : prepared.points[j]) c += dead_points.count(id) ? 0 : 1;
      if (c < 2) {
        view_alive[j] = false;
        changed = true;
      }
    }
  }
  {
    Problem kept;
    for (size_t j = 0; j < prepared.views.size(); ++j) {
      if (!view_alive[j]) {
        out.dropped_views.push_back(prepared.views[j].input);
        continue;
      }
      PreparedView pv = prepared.views[j];
      for (const auto& [id, x] : prepared.points[j]) {
        if (dead_points.count(id)) continue;
        auto [it, inserted] = point_index.emplace(id, static_cast<int>(kept.point_ids.size()));
        if (inserted) {
          kept.point_ids.push_back(id);
          kept.point_obs.emplace_back();
        }
        Obs o;
        o.point = it->second;
        o.px = x;
        o.ray = (pv.Hinv * x.homogeneous()).normalized();
        if (auto w = pv.whitening.find(id); w != pv.whitening.end()) o.W = w->second;
        kept.point_obs[o.point].emplace_back(static_cast<int>(kept.views.size()), static_cast<int>(pv.obs.size()));
        pv.obs.push_back(o);
      }
      kept.views.push_back(std::move(pv));
    }
    out.problem = std::move(kept);
  }
  // Every point of the prepared views that did not make it (pruned, or seen only in pruned views), sorted.
  std::set<std::string> dropped;
  for (const auto& pts : prepared.points)
    for (const auto& [id, x] : pts)
      if (!point_index.count(id)) dropped.insert(id);
  out.dropped_points.assign(dropped.begin(), dropped.end());
  for (const auto& v : out.problem.views) out.num_observations += static_cast<int>(v.obs.size());
  const int num_points = static_cast<int>(out.problem.point_ids.size());
  const int num_views = static_cast<int>(out.problem.views.size());
  if (num_points < 2)
    return fail(Status::kTooFewPoints, std::to_string(num_points) + " point(s) seen in >= 2 views, need 2 (Thm 2)");
  if (num_views < 2) return fail(Status::kTooFewViews, std::to_string(num_views) + " usable view(s), need 2");

  return out;
}

// Parallax of every point (B.5): mean over ordered view pairs of |x_k - dehom(H_k H_j^-1 x_j)| (px).
// Metric mode (the plane at infinity, docs/math.md §B.5): f_k * angle(ray_j, ray_k), f_k = sqrt|det K_k R_k|;
// the pixel transfer is unbounded there once the transferred direction leaves view k's front half-space.
std::vector<double> Parallax(const Problem& pb, int max_views, bool metric) {
  std::vector<double> par(pb.point_ids.size(), 0.0);
  for (size_t i = 0; i < pb.point_ids.size(); ++i) {
    const auto& po = pb.point_obs[i];
    const int nv = std::min<int>(po.size(), max_views);
    double s = 0;
    int c = 0;
    for (int a = 0; a < nv; ++a) {
      for (int b = 0; b < nv; ++b) {
        if (a == b) continue;
        const PreparedView& va = pb.views[po[a].first];
        const PreparedView& vb = pb.views[po[b].first];
        const Eigen::Vector3d& ra = va.obs[po[a].second].ray;
        double d = 0;
        if (metric) {
          const Eigen::Vector3d& rb = vb.obs[po[b].second].ray;  // unit world directions R^T K^-1 x
          d = std::sqrt(std::abs(vb.H.determinant())) * std::atan2(ra.cross(rb).norm(), ra.dot(rb));
        } else {
          d = (Dehomogenize(vb.H * ra) - vb.obs[po[b].second].px).norm();
        }
        if (std::isfinite(d)) {
          s += d;
          ++c;
        }
      }
    }
    par[i] = c > 0 ? s / c : 0.0;
  }
  return par;
}

MetricGauge MetricGaugeFrom(const Estimate& e, const std::vector<int>& refs, const RefPlaneOptions& options) {
  MetricGauge g;
  if (refs.size() == 4 && options.reference_world) {
    // Least squares s, t with s X_k + t = W_k: s = sum (X_k - mean X).(W_k - mean W) / sum |X_k - mean X|^2.
    g.kind = MetricGauge::Kind::kReferenceWorld;
    const std::array<Eigen::Vector3d, 4>& w = *options.reference_world;
    std::array<Eigen::Vector3d, 4> xr;
    for (int k = 0; k < 4; ++k) xr[k] = e.X[refs[k]].head<3>() / e.X[refs[k]][3];
    for (int k = 0; k < 4; ++k) g.center += xr[k] / 4.0, g.origin += w[k] / 4.0;
    double num = 0, den = 0;
    for (int k = 0; k < 4; ++k) {
      num += (xr[k] - g.center).dot(w[k] - g.origin);
      den += (xr[k] - g.center).squaredNorm();
    }
    g.scale = den > 0 ? num / den : 1.0;
  } else if (refs.size() == 4) {
    g.kind = MetricGauge::Kind::kReferenceSide;
    std::array<Eigen::Vector3d, 4> xr;
    for (int k = 0; k < 4; ++k) xr[k] = e.X[refs[k]].head<3>() / e.X[refs[k]][3];
    for (int k = 0; k < 4; ++k) g.center += xr[k] / 4.0;
    double side = 0;
    for (int k = 0; k < 4; ++k) side += (xr[k] - xr[(k + 1) % 4]).norm() / 4.0;
    g.scale = side > 0 ? options.metric_reference_side / side : 1.0;
  } else {
    int cnt = 0;
    for (size_t i = 0; i < e.X.size(); ++i)
      if (e.used[i]) {
        g.center += e.X[i].head<3>();
        ++cnt;
      }
    g.center /= std::max(cnt, 1);
    double r2 = 0;
    for (size_t i = 0; i < e.X.size(); ++i)
      if (e.used[i]) r2 += (e.X[i].head<3>() - g.center).squaredNorm();
    g.scale = r2 > 0 ? 1.0 / std::sqrt(r2 / std::max(cnt, 1)) : 1.0;
  }
  return g;
}

void ApplyMetricGauge(const MetricGauge& g, Estimate* e) {
  for (Eigen::Vector4d& x : e->X)
    if (x[3] != 0) x.head<3>() = g.scale * (x.head<3>() / x[3] - g.center) + g.origin, x[3] = 1;
  for (Eigen::Vector3d& q : e->Q) q = g.scale * (q - g.center) + g.origin;
}

PredictedError PredictError(const Problem& pb, const Estimate& e, const std::vector<double>& jacobian_sv,
                            const RefPlaneOptions& options) {
  PredictedError out;
  double sum = 0;
  int cnt = 0, n_used = 0;
  for (size_t i = 0; i < e.used.size(); ++i) n_used += e.used[i] ? 1 : 0;
  for (size_t j = 0; j < pb.views.size(); ++j)
    for (const Obs& o : pb.views[j].obs)
      if (e.used[o.point]) {
        sum += (Dehomogenize(Project(pb.views[j].H, e.X[o.point], e.Q[j])) - o.px).squaredNorm();
        ++cnt;
      }
  const int m = static_cast<int>(pb.views.size());
  const double redundancy = 2.0 * cnt - (3.0 * (n_used + m) - 4.0);
  out.sigma_configured = options.pixel_sigma > 0;
  out.sigma_px = out.sigma_configured ? options.pixel_sigma : std::sqrt(sum / std::max(redundancy, 1.0));
  out.jacobian_singular_values = jacobian_sv;
  double inv2 = 0;
  for (double sk : jacobian_sv) inv2 += 1.0 / std::max(sk * sk, 1e-300);
  out.predicted_error = jacobian_sv.empty() ? std::numeric_limits<double>::infinity() : out.sigma_px * std::sqrt(inv2);
  if ((out.sigma_px == 0 && !jacobian_sv.empty()) || !options.predict_error) out.predicted_error = 0;
  if (!options.predict_error) out.jacobian_singular_values.clear();
  return out;
}

RefPlaneStepStatus JudgeStatus(const StatusInputs& in, const RefPlaneOptions& options) {
  RIGRECON_CHECK(in.problem != nullptr && in.views != nullptr && in.estimate != nullptr && in.parallax != nullptr &&
                 in.prediction != nullptr);
  const Problem& pb = *in.problem;
  const std::vector<View>& views = *in.views;
  const Estimate& e = *in.estimate;
  const std::vector<double>& par = *in.parallax;
  const PredictedError& pr = *in.prediction;
  const int n = static_cast<int>(pb.point_ids.size());
  const double maxpar = par.empty() ? 0.0 : *std::max_element(par.begin(), par.end());
  std::ostringstream msg;
  if (!e.ns_unit.message.empty()) msg << e.ns_unit.message << "; ";
  if (!e.ns.message.empty() && e.ns.message != e.ns_unit.message) msg << e.ns.message << "; ";
  Status st = Status::kOk;
  // Points left in S exactly on the reference plane (no parallax): each adds the null vector (X_i at point i,
  // 0 elsewhere), and the true solution is NOT in the null space any more (P_i - Q_j would have to be parallel
  // to X_i for every j), so the null space is 3 + #on-plane: with ONE such point it has the generic dimension 4
  // and the computed "solution" is that point's spurious vector. Hence the explicit parallax test.
  std::vector<std::string> flat;
  for (int i = 0; i < n; ++i)
    if (e.used[i] && par[i] <= 1e-9 * std::max(maxpar, 1e-300)) flat.push_back(pb.point_ids[i]);
  if (!flat.empty()) {
    st = Status::kCriticalConfiguration;
    msg << flat.size() << " point(s) in S have no parallax (on the reference plane, Eq 18), e.g. " << flat[0]
        << " (on the plane, or on a line through all centres that see it: Thm 3 b); exclude them (NearPlaneMode)";
    const std::string why = DescribeCritical(pb, views, par);
    if (!why.empty()) msg << "; " << why;
  } else if (in.null_space_dimension > 4) {
    st = Status::kCriticalConfiguration;
    const std::string why = DescribeCritical(pb, views, par);
    msg << "null space of S has dimension " << in.null_space_dimension << " > 4 although the visibility suffices"
        << (why.empty() ? std::string(" (configuration not recognised)") : ": " + why);
  } else if (!std::isfinite(in.rms_px)) {
    st = Status::kNumericalFailure;
    msg << "non-finite reprojection error";
  } else if (!(pr.predicted_error <= options.max_predicted_error)) {
    st = Status::kIllConditioned;
    const std::string why = DescribeCritical(pb, views, par);
    msg << "predicted 3-D error " << pr.predicted_error << " of the scene > " << options.max_predicted_error
        << " (docs/math.md B.11: sigma " << pr.sigma_px << " px " << (pr.sigma_configured ? "configured" : "from residuals")
        << ", weakest direction s_5 = " << (pr.jacobian_singular_values.empty() ? 0.0 : pr.jacobian_singular_values[0])
        << " px per unit relative change): near-critical configuration" << (why.empty() ? std::string() : ": " + why);
  } else if (options.min_singular_value_ratio > 0 && in.singular_value_ratio < options.min_singular_value_ratio) {
    st = Status::kIllConditioned;
    msg << "singular value ratio " << in.singular_value_ratio << " < " << options.min_singular_value_ratio
        << " (legacy gate min_singular_value_ratio)";
  }
  std::string m = msg.str();
  if (m.size() >= 2 && m.compare(m.size() - 2, 2, "; ") == 0) m.resize(m.size() - 2);
  RefPlaneStepStatus out;
  out.status = st;
  out.message = std::move(m);
  return out;
}

RefPlaneSolver::RefPlaneSolver(RefPlaneOptions options)
    : options_(std::move(options)), sparse_(std::make_unique<internal::SparseNullSpaceSolver>()) {
  options_.Check();
}
RefPlaneSolver::~RefPlaneSolver() = default;
RefPlaneSolver::RefPlaneSolver(RefPlaneSolver&&) noexcept = default;
RefPlaneSolver& RefPlaneSolver::operator=(RefPlaneSolver&&) noexcept = default;

RefPlaneResult RefPlaneSolver::Solve(const std::vector<View>& views, const std::array<std::string, 4>& reference) {
  const auto t_start = Clock::now();
  const RefPlaneOptions& opt = options_;
  RefPlaneResult res;
  res.reference = reference;
  res.frame_kind = opt.metric ? FrameKind::kMetric : FrameKind::kProjective;
  res.num_views_given = static_cast<int>(views.size());
  {
    std::set<std::string> ids;
    for (const View& v : views)
      for (const auto& [id, x] : v.points) ids.insert(id);
    res.num_points_given = static_cast<int>(ids.size());
  }
  auto finish = [&](Status st, std::string msg) -> RefPlaneResult {
    res.status = res.linear_status = st;
    res.message = res.linear_message = std::move(msg);
    res.timings.total_ms = MsSince(t_start);
    return std::move(res);
  };
  // 1. Per view H_j (B.1) or K_j R_j (B.7).
  auto t0 = Clock::now();
  const PreparedViews prepared = PrepareViews(views, reference, opt);
  res.timings.homographies_ms = MsSince(t0);
  res.dropped_views = prepared.dropped_views;
  if (!prepared.ok()) {
    std::sort(res.dropped_views.begin(), res.dropped_views.end());
    return finish(prepared.status, prepared.message);
  }
  // 2. Pruning and the unit rays p' (B.2).
  BuiltProblem built = BuildProblem(prepared, opt);
  res.dropped_views.insert(res.dropped_views.end(), built.dropped_views.begin(), built.dropped_views.end());
  std::sort(res.dropped_views.begin(), res.dropped_views.end());
  res.dropped_points = built.dropped_points;
  const Problem& pb = built.problem;
  std::map<std::string, int> point_index;
  for (size_t i = 0; i < pb.point_ids.size(); ++i) point_index[pb.point_ids[i]] = static_cast<int>(i);
  res.num_views_used = static_cast<int>(pb.views.size());
  res.num_points_used = static_cast<int>(pb.point_ids.size());
  res.num_observations_used = built.num_observations;
  if (!built.ok()) return finish(built.status, built.message);

  Core core(opt, sparse_.get(), pb);
  // 3. Visibility sufficiency (Sec 5).
  res.visibility_dofs = 3 * (res.num_points_used + res.num_views_used) - 4;
  if (opt.check_visibility) {
    t0 = Clock::now();
    const auto [rank, dofs] = core.VisibilityRank();
    res.visibility_rank = rank;
    res.timings.visibility_check_ms = MsSince(t0);
    if (rank < dofs) {
      return finish(Status::kInsufficientVisibility,
                    "rank of S for generic points with this visibility is " + std::to_string(rank) + " < " +
                        std::to_string(dofs) + " = 3(n+m)-4: the visibility pattern does not determine the scene");
    }
  }

  // 4. Parallax ranking and exclusion of near-plane points (B.5).
  t0 = Clock::now();
  const int n = res.num_points_used;
  const std::vector<double> par = Parallax(pb, opt.parallax_max_views, opt.metric);
  const double maxpar = *std::max_element(par.begin(), par.end());
  std::vector<double> dis(n);
  for (int i = 0; i < n; ++i) {
    dis[i] = maxpar > 0 ? par[i] / maxpar : 0.0;
    res.parallax_px[pb.point_ids[i]] = par[i];
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return par[a] < par[b]; });
  auto exclusion_ok = [&](const std::vector<bool>& ex) {
    for (const PreparedView& v : pb.views) {
      int c = 0;
      for (const Obs& o : v.obs) c += ex[o.point] ? 0 : 1;
      if (c < 2) return false;
    }
    int kept = 0;
    for (bool b : ex) kept += b ? 0 : 1;
    return kept >= 2;
  };
  std::vector<bool> excluded(n, false);
  if (opt.near_plane == NearPlaneMode::kThreshold || opt.near_plane == NearPlaneMode::kFixedCount) {
    std::vector<bool> ex(n, false);
    for (int k = 0; k < n; ++k) {
      const int i = order[k];
      const bool take = opt.near_plane == NearPlaneMode::kThreshold ? dis[i] < opt.near_plane_threshold
                                                                    : k < opt.near_plane_count;
      if (!take) continue;
      ex[i] = true;
      if (!exclusion_ok(ex)) ex[i] = false;
    }
    excluded = ex;
  } else if (opt.near_plane == NearPlaneMode::kIterative) {
    int kmax = 0;
    while (kmax < n / 2 && kmax < opt.near_plane_max_excluded && dis[order[kmax]] < opt.near_plane_candidate_dis)
      ++kmax;
    if (kmax > 0) {
      // Every k is tried (the RMS is not monotone in k: stopping early missed 9 on-plane points, C.4).
      double best = std::numeric_limits<double>::infinity();
      std::vector<bool> ex(n, false);
      for (int k = 0; k <= kmax; ++k) {
        if (k > 0) ex[order[k - 1]] = true;
        if (!exclusion_ok(ex)) continue;
        const Estimate e = core.Solve(ex, dis, /*reweight=*/false);
        // A solve whose null space is still > 4-dimensional (exactly on-plane points left in S) is no candidate.
        if (!e.ok || NullDimension(e.ns, opt.rank_tolerance) > 4) continue;
        if (e.rms < best * (1 - opt.near_plane_min_improvement) - 1e-9) {
          best = e.rms;
          excluded = ex;
        }
      }
    }
  }
  res.timings.near_plane_ms = MsSince(t0);

  // 5. Final estimate.
  t0 = Clock::now();
  Estimate e = core.Solve(excluded, dis, /*reweight=*/true);
  res.timings.null_space_ms = MsSince(t0);
  if (!e.ok) return finish(Status::kNumericalFailure, "null space: " + e.message);
  res.path_used = e.path;
  res.reweight_iterations = e.reweights;
  res.sparse_iterations = e.ns_unit.iterations;
  // Diagnostics of the unit-ray S (depends on the data only, not on the previous iterate).
  res.smallest_singular_values = e.ns_unit.smallest_singular_values;
  res.largest_singular_value = e.ns_unit.largest_singular_value;
  const auto& sv = e.ns_unit.smallest_singular_values;
  res.singular_value_ratio = sv.size() >= 5 ? sv[4] / std::max(sv[3], 1e-300) : 0.0;
  const auto& svf = e.ns.smallest_singular_values;
  res.singular_value_ratio_final = svf.size() >= 5 ? svf[4] / std::max(svf[3], 1e-300) : 0.0;
  res.null_space_dimension = NullDimension(e.ns_unit, opt.rank_tolerance);

  t0 = Clock::now();
  const std::vector<double> jacobian_sv =
      opt.predict_error ? core.RelativeJacobianSingularValues(e) : std::vector<double>{0.0};
  res.timings.conditioning_ms = MsSince(t0);

  // 6. Metric gauge (B.7, B.12).
  if (opt.metric) {
    std::vector<int> refs;
    for (const auto& id : reference) {
      auto it = point_index.find(id);
      // Used or excluded (then triangulated, finite in metric mode): either way a position.
      if (it != point_index.end() && e.X[it->second][3] != 0) refs.push_back(it->second);
    }
    ApplyMetricGauge(MetricGaugeFrom(e, refs, opt), &e);
  }

  // 7. Output.
  std::vector<double> per_view;
  std::vector<bool> is_reference(n, false);
  for (const auto& id : reference)
    if (auto it = point_index.find(id); it != point_index.end()) is_reference[it->second] = true;
  res.rms_px = EstimateRms(pb, e, &per_view, &is_reference);
  res.rms_px_unit_rays = e.rms_unit_rays;
  for (int i = 0; i < n; ++i) {
    const std::string& id = pb.point_ids[i];
    if (excluded[i]) res.excluded_points.push_back(id);
    if (e.X[i][3] != 0) {
      res.points[id] = e.X[i].head<3>() / e.X[i][3];
    } else {
      res.plane_points[id] = e.X[i].head<3>();
    }
  }
  if (!opt.metric) {
    res.plane_points[reference[0]] = Eigen::Vector3d::UnitX();
    res.plane_points[reference[1]] = Eigen::Vector3d::UnitY();
    res.plane_points[reference[2]] = Eigen::Vector3d::UnitZ();
    res.plane_points[reference[3]] = Eigen::Vector3d::Ones();
  }
  for (size_t j = 0; j < pb.views.size(); ++j) {
    ViewResult vr;
    vr.input_index = pb.views[j].input;
    vr.camera = views[vr.input_index].camera;
    vr.utime = views[vr.input_index].utime;
    vr.center = e.Q[j];
    vr.H = pb.views[j].H;
    vr.P << vr.H, -vr.H * e.Q[j];
    vr.num_points = static_cast<int>(pb.views[j].obs.size());
    vr.rms_px = per_view[j];
    res.views.push_back(std::move(vr));
  }

  // 8. Noise-aware conditioning (docs/math.md §B.11), on the final estimate (S's columns; the metric gauge does
  // not change the pixels).
  const PredictedError prediction = PredictError(pb, e, jacobian_sv, opt);
  res.sigma_px = prediction.sigma_px;
  res.sigma_configured = prediction.sigma_configured;
  res.jacobian_singular_values = prediction.jacobian_singular_values;
  res.predicted_error = res.predicted_error_linear = prediction.predicted_error;
  res.max_predicted_error = opt.max_predicted_error;

  // 9. Status (B.10 / Sec 5).
  StatusInputs si;
  si.problem = &pb;
  si.views = &views;
  si.estimate = &e;
  si.parallax = &par;
  si.null_space_dimension = res.null_space_dimension;
  si.singular_value_ratio = res.singular_value_ratio;
  si.rms_px = res.rms_px;
  si.prediction = &prediction;
  RefPlaneStepStatus st = JudgeStatus(si, opt);
  return finish(st.status, std::move(st.message));
}

RefPlaneResult SolveRefPlane(const std::vector<View>& views, const std::array<std::string, 4>& reference,
                             const RefPlaneOptions& options) {
  RefPlaneSolver solver(options);
  return solver.Solve(views, reference);
}

double ReprojectionRms(const RefPlaneResult& result, const std::vector<View>& views) {
  return ReprojectionRms(result, views, /*include_reference=*/false);
}

double ReprojectionRms(const RefPlaneResult& result, const std::vector<View>& views, bool include_reference) {
  std::set<std::string> refs;
  if (!include_reference) refs.insert(result.reference.begin(), result.reference.end());
  double sum = 0;
  int cnt = 0;
  for (const ViewResult& v : result.views) {
    if (v.input_index < 0 || v.input_index >= static_cast<int>(views.size())) continue;
    for (const auto& [id, x] : views[v.input_index].points) {
      if (refs.count(id)) continue;  // non-reference observations, both modes (B.4)
      Eigen::Vector4d xh;
      if (auto it = result.points.find(id); it != result.points.end()) {
        xh << it->second, 1.0;
      } else if (auto jt = result.plane_points.find(id); jt != result.plane_points.end()) {
        xh << jt->second, 0.0;
      } else {
        continue;
      }
      sum += (Dehomogenize(v.P * xh) - x).squaredNorm();
      ++cnt;
    }
  }
  return cnt > 0 ? std::sqrt(sum / cnt) : 0.0;
}

}  // namespace rigrecon::refplane
