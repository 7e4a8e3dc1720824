#include "timesync/time_offsets.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Cholesky>

#include "common/check.h"
#include "linalg/linalg.h"

namespace rigrecon::timesync {

void TimeOffsetOptions::Check() const {
  auto bad = [](const std::string& what) { throw InputError("time offset options: " + what); };
  if (!(max_offset_us > 0.0) || !std::isfinite(max_offset_us)) bad("max_offset_us must be positive");
  if (!(knot_spacing_frames > 0.0) || !std::isfinite(knot_spacing_frames)) bad("knot_spacing_frames must be > 0");
  if (!(scan_step_frames > 0.0 && scan_step_frames <= 1.0)) bad("scan_step_frames must be in (0, 1]");
  if (max_iterations < 1) bad("max_iterations must be >= 1");
  if (!(offset_tolerance_us > 0.0)) bad("offset_tolerance_us must be > 0");
  if (!(max_std_us > 0.0)) bad("max_std_us must be > 0");
  if (!(min_observability > 0.0 && min_observability < 1.0)) bad("min_observability must be in (0, 1)");
  if (!(min_noise_sigma_px >= 0.0) || !std::isfinite(min_noise_sigma_px)) bad("min_noise_sigma_px must be >= 0");
  if (min_samples_per_point < 4) bad("min_samples_per_point must be >= 4");
}

const char* StatusName(TimeOffsetStatus status) {
  switch (status) {
    case TimeOffsetStatus::kOk: return "OK";
    case TimeOffsetStatus::kInvalidInput: return "INVALID_INPUT";
    case TimeOffsetStatus::kTooFewPoints: return "TOO_FEW_POINTS";
    case TimeOffsetStatus::kTooShortOverlap: return "TOO_SHORT_OVERLAP";
    case TimeOffsetStatus::kOffsetsUnobservable: return "OFFSETS_UNOBSERVABLE";
    case TimeOffsetStatus::kOffsetOutOfRange: return "OFFSET_OUT_OF_RANGE";
    case TimeOffsetStatus::kNoConvergence: return "NO_CONVERGENCE";
    case TimeOffsetStatus::kNumericalFailure: return "NUMERICAL_FAILURE";
  }
  return "UNKNOWN";
}

std::string TimeOffsetSummary::BriefReport() const {
  std::string s = std::string("time offsets: ") + StatusName(status);
  char buf[160];
  for (std::size_t k = 1; k < cameras.size(); ++k) {
    std::snprintf(buf, sizeof buf, ", %s %+.1f +- %.1f us", cameras[k].id.c_str(), cameras[k].offset_us,
                  cameras[k].std_us);
    s += buf;
  }
  std::snprintf(buf, sizeof buf, "; rank %d, J=%d, %d samples, rms %.3g px, %d iterations, %.1f ms (start %.1f ms)",
                motion_rank, num_knots, num_samples, rms_px, iterations, total_ms, start_ms);
  s += buf;
  if (!message.empty()) s += ": " + message;
  return s;
}

namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Uniform cubic B-spline on [lo, lo + nseg h] (docs/math.md §D.2): J = nseg + 3 coefficients; a time outside the
// domain evaluates the end segment's polynomial (smooth extrapolation).
struct Spline {
  double lo = 0.0, h = 1.0;
  int nseg = 1;
  int J() const { return nseg + 3; }
  // First coefficient index, the 4 weights and their time derivatives (per second).
  int Eval(double T, double w[4], double dw[4]) const {
    const double s = (T - lo) / h;
    int i = static_cast<int>(std::floor(s));
    i = std::clamp(i, 0, nseg - 1);
    const double u = s - i, u2 = u * u, u3 = u2 * u, m = 1.0 - u;
    w[0] = m * m * m / 6.0;
    w[1] = (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0;
    w[2] = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0;
    w[3] = u3 / 6.0;
    dw[0] = -0.5 * m * m / h;
    dw[1] = (1.5 * u2 - 2.0 * u) / h;
    dw[2] = (-1.5 * u2 + u + 0.5) / h;
    dw[3] = 0.5 * u2 / h;
    return i;
  }
  static Spline Over(double lo, double hi, double spacing) {
    Spline s;
    s.lo = lo;
    s.nseg = std::max(1, static_cast<int>(std::ceil((hi - lo) / spacing - 1e-9)));
    s.h = std::max(hi - lo, 1e-9) / s.nseg;
    return s;
  }
};

// One point's track: camera index, times on its camera's clock (s, from the common origin), pixels (n x 2).
struct Group {
  int camera = 0;
  std::vector<double> tau;
  Eigen::MatrixXd Y;
};

// G = B(T) Phi and optionally D = B'(T) Phi for T = tau - d.
void BasisTimesPhi(const Spline& sp, const Eigen::MatrixXd& Phi, const std::vector<double>& tau, double d,
                   Eigen::MatrixXd* G, Eigen::MatrixXd* D) {
  const auto n = static_cast<Eigen::Index>(tau.size());
  G->setZero(n, Phi.cols());
  if (D != nullptr) D->setZero(n, Phi.cols());
  double w[4], dw[4];
  for (Eigen::Index i = 0; i < n; ++i) {
    const int i0 = sp.Eval(tau[static_cast<std::size_t>(i)] - d, w, dw);
    for (int q = 0; q < 4; ++q) {
      G->row(i) += w[q] * Phi.row(i0 + q);
      if (D != nullptr) D->row(i) += dw[q] * Phi.row(i0 + q);
    }
  }
}

// Least-squares a = argmin ||Y - G a|| through the 5x5 normal matrix. false if G is rank deficient.
bool Project(const Eigen::MatrixXd& G, const Eigen::MatrixXd& Y, Eigen::MatrixXd* Gram_inv,
             Eigen::MatrixXd* a) {
  const Eigen::MatrixXd Gram = G.transpose() * G;
  const Eigen::LLT<Eigen::MatrixXd> llt(Gram);
  if (llt.info() != Eigen::Success) return false;
  const double scale = Gram.diagonal().maxCoeff();
  if (!(scale > 0.0) || llt.matrixL().toDenseMatrix().diagonal().minCoeff() <= 1e-7 * std::sqrt(scale)) return false;
  *Gram_inv = llt.solve(Eigen::MatrixXd::Identity(Gram.rows(), Gram.cols()));
  *a = *Gram_inv * (G.transpose() * Y);
  return true;
}

// The joint fit (variable projection): x = (vec Phi (5J, column-major), d_1..d_{K-1}).
class JointFit {
 public:
  // R: dimension of the motion subspace (5, or less for motions that span fewer dimensions).
  JointFit(const Spline& sp, const std::vector<Group>& groups, int K, int R)
      : sp_(sp), groups_(groups), K_(K), R_(R) {}

  int Dim() const { return R_ * sp_.J() + K_ - 1; }
  int DIndex(int k) const { return R_ * sp_.J() + k - 1; }

  // Cost (sum of squared residuals) with the a_c eliminated; +inf if some projection fails. With H, g: the
  // Gauss-Newton matrix (Kaufman = exact Schur complement) and gradient J^T r; N: per camera sum ||dpred/dd||^2.
  double Evaluate(const Eigen::MatrixXd& Phi, const Eigen::VectorXd& d, Eigen::MatrixXd* H, Eigen::VectorXd* g,
                  Eigen::VectorXd* N) const {
    const int J = sp_.J();
    if (H != nullptr) {
      H->setZero(Dim(), Dim());
      g->setZero(Dim());
      N->setZero(K_);
    }
    double cost = 0.0;
    Eigen::MatrixXd G, D, a, M, BtG, Btv, Bte, Gi;
    double w[4], dw[4];
    for (const Group& grp : groups_) {
      const double dk = d[grp.camera];
      BasisTimesPhi(sp_, Phi, grp.tau, dk, &G, H != nullptr ? &D : nullptr);
      if (!Project(G, grp.Y, &Gi, &a)) return std::numeric_limits<double>::infinity();
      const Eigen::MatrixXd e = grp.Y - G * a;
      cost += e.squaredNorm();
      if (H == nullptr) continue;
      // dpred/dd_k = -B'(T) Phi a (T = tau - d_k); projected: v = (I - P) Dd.
      const Eigen::MatrixXd Dd = -D * a;
      const Eigen::MatrixXd v = Dd - G * (Gi * (G.transpose() * Dd));
      M.setZero(J, J);
      BtG.setZero(J, R_);
      Btv.setZero(J, 2);
      Bte.setZero(J, 2);
      for (std::size_t i = 0; i < grp.tau.size(); ++i) {
        const auto ii = static_cast<Eigen::Index>(i);
        const int i0 = sp_.Eval(grp.tau[i] - dk, w, dw);
        for (int q = 0; q < 4; ++q) {
          BtG.row(i0 + q) += w[q] * G.row(ii);
          Btv.row(i0 + q) += w[q] * v.row(ii);
          Bte.row(i0 + q) += w[q] * e.row(ii);
          for (int q2 = 0; q2 < 4; ++q2) M(i0 + q, i0 + q2) += w[q] * w[q2];
        }
      }
      M.noalias() -= BtG * Gi * BtG.transpose();  // B^T (I - P) B
      const Eigen::MatrixXd S = a * a.transpose();
      for (int m1 = 0; m1 < R_; ++m1)
        for (int m2 = 0; m2 < R_; ++m2) H->block(m1 * J, m2 * J, J, J).noalias() += S(m1, m2) * M;
      const Eigen::MatrixXd gPhi = Bte * a.transpose();  // J x 5
      for (int m1 = 0; m1 < R_; ++m1) g->segment(m1 * J, J) += gPhi.col(m1);
      if (grp.camera > 0) {
        const int kd = DIndex(grp.camera);
        const Eigen::MatrixXd hPhid = Btv * a.transpose();  // J x 5
        for (int m1 = 0; m1 < R_; ++m1) {
          H->block(m1 * J, kd, J, 1) += hPhid.col(m1);
          H->block(kd, m1 * J, 1, J) += hPhid.col(m1).transpose();
        }
        (*H)(kd, kd) += v.squaredNorm();
        (*g)[kd] += (v.array() * e.array()).sum();
      }
      (*N)[grp.camera] += Dd.squaredNorm();
    }
    return cost;
  }

  // Adds mu (I_5 (x) Phi Phi^T) to the Phi block: fixes the gauge Phi -> Phi G (its tangent vec(Phi dG) is the
  // exact null space of H when Phi is orthonormal); leaves the offsets' marginal unchanged.
  void AddGaugePenalty(const Eigen::MatrixXd& Phi, Eigen::MatrixXd* H) const {
    const int J = sp_.J();
    const double mu = std::max(H->diagonal().head(R_ * J).mean(), 1e-300);
    const Eigen::MatrixXd PPt = mu * Phi * Phi.transpose();
    for (int m = 0; m < R_; ++m) H->block(m * J, m * J, J, J) += PPt;
  }

 private:
  const Spline& sp_;
  const std::vector<Group>& groups_;
  int K_, R_;
};

Eigen::MatrixXd Orthonormal(const Eigen::MatrixXd& Phi) { return linalg::HouseholderQ(Phi, true); }

// Least-squares spline coefficients (J x 5) of the functions given at times T (rows of Z).
Eigen::MatrixXd FitSpline(const Spline& sp, const std::vector<double>& T, const Eigen::MatrixXd& Z) {
  const int J = sp.J();
  Eigen::MatrixXd BtB = Eigen::MatrixXd::Zero(J, J), BtZ = Eigen::MatrixXd::Zero(J, Z.cols());
  double w[4], dw[4];
  for (std::size_t i = 0; i < T.size(); ++i) {
    const int i0 = sp.Eval(T[i], w, dw);
    for (int q = 0; q < 4; ++q) {
      BtZ.row(i0 + q) += w[q] * Z.row(static_cast<Eigen::Index>(i));
      for (int q2 = 0; q2 < 4; ++q2) BtB(i0 + q, i0 + q2) += w[q] * w[q2];
    }
  }
  // A tiny ridge keeps coefficients without samples (gaps) determined; relative 1e-10 of the diagonal.
  BtB.diagonal().array() += 1e-10 * BtB.diagonal().maxCoeff();
  return linalg::SolveLdlt(BtB, BtZ);
}

// Re-expresses the spline functions Phi on `from` (time T_from = T + shift) as coefficients on `to`.
Eigen::MatrixXd Respline(const Spline& from, const Eigen::MatrixXd& Phi, double shift, const Spline& to) {
  std::vector<double> T;
  for (int i = 0; i < 4 * to.nseg; ++i) T.push_back(to.lo + (i + 0.5) * to.h / 4.0);
  std::vector<double> Tf(T.size());
  for (std::size_t i = 0; i < T.size(); ++i) Tf[i] = T[i] + shift;
  Eigen::MatrixXd G;
  BasisTimesPhi(from, Phi, Tf, 0.0, &G, nullptr);
  return Orthonormal(FitSpline(to, T, G));
}

struct Prepared {
  std::vector<std::vector<Group>> per_camera;  // usable tracks (all samples), per camera
  double period_s = 0.0;
  int64_t origin = 0;
};

}  // namespace

bool EstimateTimeOffsets(const TimeOffsetProblem& problem, const TimeOffsetOptions& options,
                         TimeOffsetSummary* summary) {
  const auto t_start = Clock::now();
  TimeOffsetSummary& s = *summary;
  s = TimeOffsetSummary();
  auto fail = [&](TimeOffsetStatus st, const std::string& msg) {
    s.status = st;
    s.message = msg;
    s.total_ms = MsSince(t_start);
    return false;
  };
  const int K = static_cast<int>(problem.cameras.size());
  if (K < 1) return fail(TimeOffsetStatus::kInvalidInput, "no cameras");
  s.cameras.resize(static_cast<std::size_t>(K));

  // ---- Input: usable tracks, frame period, time origin (the reference camera's first sample).
  Prepared prep;
  prep.per_camera.resize(static_cast<std::size_t>(K));
  std::vector<double> intervals;
  bool have_origin = false;
  for (int k = 0; k < K; ++k) {
    const CameraTracks& cam = problem.cameras[static_cast<std::size_t>(k)];
    s.cameras[static_cast<std::size_t>(k)].id = cam.id;
    for (const PointTrack& pt : cam.points) {
      for (std::size_t i = 0; i < pt.samples.size(); ++i) {
        const TrackSample& x = pt.samples[i];
        if (!std::isfinite(x.u) || !std::isfinite(x.v))
          return fail(TimeOffsetStatus::kInvalidInput, "camera '" + cam.id + "' point '" + pt.id + "': non-finite pixel");
        if (i > 0 && x.utime <= pt.samples[i - 1].utime)
          return fail(TimeOffsetStatus::kInvalidInput,
                      "camera '" + cam.id + "' point '" + pt.id + "': utimes not strictly increasing");
        if (i > 0) intervals.push_back(static_cast<double>(x.utime - pt.samples[i - 1].utime));
      }
      if (k == 0 && !pt.samples.empty()) {
        if (!have_origin || pt.samples[0].utime < prep.origin) prep.origin = pt.samples[0].utime;
        have_origin = true;
      }
    }
  }
  if (!have_origin) return fail(TimeOffsetStatus::kTooFewPoints, "the reference camera has no samples");
  if (intervals.empty()) return fail(TimeOffsetStatus::kTooFewPoints, "no track has two samples");
  std::nth_element(intervals.begin(), intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2),
                   intervals.end());
  prep.period_s = intervals[intervals.size() / 2] * 1e-6;
  s.frame_period_us = prep.period_s * 1e6;
  for (int k = 0; k < K; ++k) {
    const CameraTracks& cam = problem.cameras[static_cast<std::size_t>(k)];
    for (const PointTrack& pt : cam.points) {
      if (static_cast<int>(pt.samples.size()) < options.min_samples_per_point) continue;
      Group g;
      g.camera = k;
      g.Y.resize(static_cast<Eigen::Index>(pt.samples.size()), 2);
      for (std::size_t i = 0; i < pt.samples.size(); ++i) {
        g.tau.push_back(static_cast<double>(pt.samples[i].utime - prep.origin) * 1e-6);
        g.Y(static_cast<Eigen::Index>(i), 0) = pt.samples[i].u;
        g.Y(static_cast<Eigen::Index>(i), 1) = pt.samples[i].v;
      }
      prep.per_camera[static_cast<std::size_t>(k)].push_back(std::move(g));
    }
    if (prep.per_camera[static_cast<std::size_t>(k)].empty())
      return fail(TimeOffsetStatus::kTooFewPoints, "camera '" + cam.id + "' has no track with at least " +
                                                       std::to_string(options.min_samples_per_point) + " samples");
  }
  const double knot_spacing = options.knot_spacing_frames * prep.period_s;
  const double max_d = options.max_offset_us * 1e-6;

  // ---- Start (docs/math.md §D.2): anchor's subspace, 1-D scans of every other camera against it.
  // Anchor: per camera, greedily the tracks (longest first) that keep at least 60 % of the common frames (tags
  // turn away, points come and go); the camera whose set scores best (min(tracks, 8) x common frames) wins.
  int anchor = -1;
  std::vector<double> aT;
  std::vector<const Group*> a_tracks;
  double best_score = 0.0;
  for (int k = 0; k < K; ++k) {
    std::vector<const Group*> order;
    for (const auto& g : prep.per_camera[static_cast<std::size_t>(k)]) order.push_back(&g);
    std::stable_sort(order.begin(), order.end(),
                     [](const Group* x, const Group* y) { return x->tau.size() > y->tau.size(); });
    std::vector<double> common = order[0]->tau;
    std::vector<const Group*> set = {order[0]};
    for (std::size_t p = 1; p < order.size(); ++p) {
      std::vector<double> keep;
      std::set_intersection(common.begin(), common.end(), order[p]->tau.begin(), order[p]->tau.end(),
                            std::back_inserter(keep));
      if (keep.size() >= std::max<std::size_t>(20, (6 * common.size() + 9) / 10)) {
        common = std::move(keep);
        set.push_back(order[p]);
      }
    }
    const double score = static_cast<double>(std::min<std::size_t>(set.size(), 8)) * static_cast<double>(common.size());
    if (set.size() >= 3 && common.size() >= 20 && score > best_score) {
      best_score = score;
      anchor = k;
      aT = std::move(common);
      a_tracks = std::move(set);
    }
  }
  if (anchor < 0)
    return fail(TimeOffsetStatus::kTooFewPoints,
                "no camera sees 3 or more points together in 20 or more frames: the start needs one camera whose "
                "tracks span the 5-D subspace");
  Spline asp = Spline::Over(aT.front(), aT.back(), knot_spacing);
  Eigen::MatrixXd Phi;
  int R = 5;
  {
    Eigen::MatrixXd Ya(static_cast<Eigen::Index>(aT.size()), static_cast<Eigen::Index>(2 * a_tracks.size()));
    for (std::size_t p = 0; p < a_tracks.size(); ++p) {
      const Group& g = *a_tracks[p];
      std::size_t j = 0;
      for (std::size_t i = 0; i < aT.size(); ++i) {
        while (g.tau[j] < aT[i]) ++j;
        Ya.row(static_cast<Eigen::Index>(i)).segment(static_cast<Eigen::Index>(2 * p), 2) = g.Y.row(static_cast<Eigen::Index>(j));
      }
    }
    // Dimension of the motion subspace at the noise level: singular values above 3x the largest one expected
    // from noise alone (sigma (sqrt(F) + sqrt(C)), sigma from the residual beyond rank 5 when C > 5), and above
    // 1e-9 s_1 (noise-free rank). A motion spanning fewer than 5 dimensions (e.g. straight-line translation
    // without rotation: 2) is modelled with that many functions, so noise is not fitted as motion.
    const linalg::Svd svd = linalg::BdcSvd(Ya, Eigen::ComputeThinU);
    const Eigen::VectorXd& sv = svd.singular_values;
    const auto F = static_cast<double>(Ya.rows()), C = static_cast<double>(Ya.cols());
    double noise_edge = 0.0;
    if (sv.size() > 5) {
      const double sigma = std::sqrt(sv.tail(sv.size() - 5).squaredNorm() / ((F - 5) * (C - 5)));
      noise_edge = 3.0 * sigma * (std::sqrt(F) + std::sqrt(C));
    }
    for (R = 0; R < std::min<int>(5, static_cast<int>(sv.size())); ++R)
      if (!(sv[R] > noise_edge && sv[R] > 1e-9 * sv[0])) break;
    s.motion_rank = R;
    if (R < 2)
      return fail(TimeOffsetStatus::kOffsetsUnobservable, "the tracks do not move (motion subspace of dimension " +
                                                              std::to_string(R) + "; docs/math.md §D.2)");
    const Eigen::MatrixXd Z = svd.U.leftCols(R);
    Phi = Orthonormal(FitSpline(asp, aT, Z));
  }
  // Scan cost of camera k at offset delta (relative to the anchor): mean squared residual outside the subspace.
  auto scan_cost = [&](int k, double delta) {
    double sum = 0.0;
    long used = 0, total = 0;
    Eigen::MatrixXd G, a;
    Eigen::MatrixXd Gi;
    for (const Group& g : prep.per_camera[static_cast<std::size_t>(k)]) {
      std::vector<double> t;
      std::vector<Eigen::Index> rows;
      for (std::size_t i = 0; i < g.tau.size(); ++i) {
        const double T = g.tau[i] - delta;
        if (T >= aT.front() && T <= aT.back()) {
          t.push_back(g.tau[i]);
          rows.push_back(static_cast<Eigen::Index>(i));
        }
      }
      total += static_cast<long>(g.tau.size());
      if (rows.size() < 8) continue;
      Eigen::MatrixXd Y(static_cast<Eigen::Index>(rows.size()), 2);
      for (std::size_t i = 0; i < rows.size(); ++i) Y.row(static_cast<Eigen::Index>(i)) = g.Y.row(rows[i]);
      BasisTimesPhi(asp, Phi, t, delta, &G, nullptr);
      if (!Project(G, Y, &Gi, &a)) continue;
      sum += (Y - G * a).squaredNorm();
      used += static_cast<long>(rows.size());
    }
    if (used < total / 2 || used == 0) return std::numeric_limits<double>::infinity();
    return sum / static_cast<double>(used);
  };
  // Grid scan over [lo, hi] (step scan_step_frames * 4), a finer one (scan_step_frames) around its minimum, then
  // a parabola through the best point and its neighbours. Sets *at_edge when the coarse minimum is at the bound.
  auto grid = [&](int k, double lo, double hi, double step, int* best_index, std::vector<double>* c) {
    const int n = std::max(3, static_cast<int>(std::ceil((hi - lo) / step)) + 1);
    c->assign(static_cast<std::size_t>(n), 0.0);
    int best = 0;
    for (int i = 0; i < n; ++i) {
      (*c)[static_cast<std::size_t>(i)] = scan_cost(k, lo + (hi - lo) * i / (n - 1));
      if ((*c)[static_cast<std::size_t>(i)] < (*c)[static_cast<std::size_t>(best)]) best = i;
    }
    *best_index = best;
    return (hi - lo) / (n - 1);
  };
  auto scan = [&](int k, double lo, double hi, bool* at_edge) {
    std::vector<double> c;
    int best = 0;
    double h = grid(k, lo, hi, 4 * options.scan_step_frames * prep.period_s, &best, &c);
    const int n = static_cast<int>(c.size());
    *at_edge = best == 0 || best == n - 1 || !std::isfinite(c[static_cast<std::size_t>(best)]);
    double x = lo + h * best;
    if (*at_edge) return x;
    const double flo = x - h, fhi = x + h;
    h = grid(k, flo, fhi, options.scan_step_frames * prep.period_s, &best, &c);
    x = flo + h * best;
    if (best > 0 && best + 1 < static_cast<int>(c.size())) {
      const double cm = c[static_cast<std::size_t>(best - 1)], c0 = c[static_cast<std::size_t>(best)],
                   cp = c[static_cast<std::size_t>(best + 1)];
      const double den = cm - 2 * c0 + cp;
      if (std::isfinite(den) && den > 0) x += 0.5 * h * (cm - cp) / den;
    }
    return x;
  };
  std::vector<double> delta(static_cast<std::size_t>(K), 0.0);  // offset relative to the anchor
  bool out_of_range = false;
  std::string out_of_range_camera;
  const double margin = prep.period_s;
  if (anchor != 0) {
    bool edge = false;
    delta[0] = scan(0, -max_d - margin, max_d + margin, &edge);
    if (edge) {
      out_of_range = true;
      out_of_range_camera = problem.cameras[static_cast<std::size_t>(anchor)].id;
    }
  }
  for (int k = 0; k < K; ++k) {
    if (k == anchor || k == 0) continue;
    bool edge = false;
    delta[static_cast<std::size_t>(k)] = scan(k, delta[0] - max_d - margin, delta[0] + max_d + margin, &edge);
    if (edge && !out_of_range) {
      out_of_range = true;
      out_of_range_camera = problem.cameras[static_cast<std::size_t>(k)].id;
    }
  }
  Eigen::VectorXd d(K);
  for (int k = 0; k < K; ++k) d[k] = delta[static_cast<std::size_t>(k)] - delta[0];
  s.start_ms = MsSince(t_start);
  auto write_offsets = [&](const Eigen::VectorXd& dd) {
    for (int k = 0; k < K; ++k) s.cameras[static_cast<std::size_t>(k)].offset_us = dd[k] * 1e6;
  };
  write_offsets(d);
  // A scan minimum at the bound is reported after the refinement: as OFFSETS_UNOBSERVABLE when the motion does
  // not fix the offsets (a flat scan), else as OFFSET_OUT_OF_RANGE whatever the refinement finds.

  // ---- Joint refinement in rounds (a round fixes the samples used: those inside the common time span).
  const auto t_refine = Clock::now();
  Spline sp = asp;
  double phi_shift = -delta[0];  // anchor time = reference time + (d_anchor = -delta[0])
  Eigen::MatrixXd H;
  Eigen::VectorXd Hs, g, Nk;
  std::vector<Group> groups;
  double cost = 0.0;
  bool converged = false;
  for (int round = 0; round < 3 && !converged; ++round) {
    ++s.rounds;
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    for (int k = 0; k < K; ++k) {
      double first = std::numeric_limits<double>::infinity(), last = -first;
      for (const Group& gr : prep.per_camera[static_cast<std::size_t>(k)]) {
        first = std::min(first, gr.tau.front());
        last = std::max(last, gr.tau.back());
      }
      lo = std::max(lo, first - d[k]);
      hi = std::min(hi, last - d[k]);
    }
    if (!(hi - lo >= 20 * prep.period_s))
      return fail(TimeOffsetStatus::kTooShortOverlap, "the cameras' time spans overlap by less than 20 frames");
    const Spline nsp = Spline::Over(lo, hi, knot_spacing);
    Phi = Respline(sp, Phi, phi_shift, nsp);
    sp = nsp;
    phi_shift = 0.0;
    groups.clear();
    s.num_samples = 0;
    for (auto& c : s.cameras) c.num_points = c.num_samples = 0;
    for (int k = 0; k < K; ++k) {
      for (const Group& gr : prep.per_camera[static_cast<std::size_t>(k)]) {
        Group sel;
        sel.camera = k;
        std::vector<Eigen::Index> rows;
        for (std::size_t i = 0; i < gr.tau.size(); ++i) {
          const double T = gr.tau[i] - d[k];
          if (T >= lo && T <= hi) rows.push_back(static_cast<Eigen::Index>(i));
        }
        if (static_cast<int>(rows.size()) < options.min_samples_per_point) continue;
        sel.Y.resize(static_cast<Eigen::Index>(rows.size()), 2);
        for (std::size_t i = 0; i < rows.size(); ++i) {
          sel.tau.push_back(gr.tau[static_cast<std::size_t>(rows[i])]);
          sel.Y.row(static_cast<Eigen::Index>(i)) = gr.Y.row(rows[i]);
        }
        auto& cs = s.cameras[static_cast<std::size_t>(k)];
        ++cs.num_points;
        cs.num_samples += static_cast<int>(rows.size());
        s.num_samples += static_cast<int>(rows.size());
        groups.push_back(std::move(sel));
      }
      if (s.cameras[static_cast<std::size_t>(k)].num_points == 0)
        return fail(TimeOffsetStatus::kTooShortOverlap,
                    "camera '" + problem.cameras[static_cast<std::size_t>(k)].id + "' has no track inside the common time span");
    }
    s.num_knots = sp.J();
    const JointFit fit(sp, groups, K, R);
    const Eigen::VectorXd d_round = d;
    cost = fit.Evaluate(Phi, d, &H, &g, &Nk);
    if (!std::isfinite(cost)) return fail(TimeOffsetStatus::kNumericalFailure, "the start subspace is rank deficient");
    if (round == 0) s.start_rms_px = std::sqrt(cost / (2.0 * s.num_samples));
    double lambda = 1e-4;
    for (int it = 0; it < options.max_iterations; ++it) {
      ++s.iterations;
      fit.AddGaugePenalty(Phi, &H);
      Hs = H.diagonal();  // undamped diagonal; H itself is damped in place below
      bool accepted = false;
      double max_step_us = 0.0;
      for (int tries = 0; tries < 12 && !accepted; ++tries) {
        Eigen::MatrixXd& A = H;  // H is recomputed after the step
        A.diagonal() = (1.0 + lambda) * Hs;
        const Eigen::LLT<Eigen::MatrixXd> llt(A);  // blocked Cholesky: A is SPD (damping, gauge penalty)
        const Eigen::VectorXd step = llt.info() == Eigen::Success ? Eigen::VectorXd(llt.solve(g)) : Eigen::VectorXd();
        if (step.size() == 0 || !step.allFinite()) {
          lambda *= 10;
          continue;
        }
        Eigen::MatrixXd Phi_new = Phi;
        for (int m = 0; m < R; ++m) Phi_new.col(m) += step.segment(m * sp.J(), sp.J());
        Eigen::VectorXd d_new = d;
        for (int k = 1; k < K; ++k) d_new[k] += step[fit.DIndex(k)];
        Phi_new = Orthonormal(Phi_new);
        const double c_new = fit.Evaluate(Phi_new, d_new, nullptr, nullptr, nullptr);
        if (std::isfinite(c_new) && c_new <= cost) {
          accepted = true;
          max_step_us = (d_new - d).cwiseAbs().maxCoeff() * 1e6;
          const double rel = (cost - c_new) / std::max(cost, 1e-300);
          Phi = Phi_new;
          d = d_new;
          cost = c_new;
          lambda = std::max(lambda / 3, 1e-12);
          if (max_step_us < options.offset_tolerance_us && rel < 1e-10) converged = true;
        } else {
          lambda *= 4;
        }
      }
      cost = fit.Evaluate(Phi, d, &H, &g, &Nk);
      if (!accepted) {  // no descent: at the minimum to machine precision (or stuck)
        converged = true;
      }
      if (converged) break;
    }
    // A new round when an offset moved by more than a frame from this round's start (the sample selection).
    if (!converged) break;  // iteration budget spent: the offsets are not determined (or the start was poor)
    converged = (d - d_round).cwiseAbs().maxCoeff() <= prep.period_s;
  }
  s.refine_ms = MsSince(t_refine);
  write_offsets(d);

  // ---- Variance (docs/math.md §D.2): Schur complement onto the offsets, sigma from the residual.
  const int J = sp.J();
  const long n_res = 2L * s.num_samples;
  const long n_par = (long{R} * J - long{R} * R) + 2L * R * static_cast<long>(groups.size()) + (K - 1);
  s.rms_px = std::sqrt(cost / static_cast<double>(n_res));
  s.noise_sigma_px = std::sqrt(cost / static_cast<double>(std::max(1L, n_res - n_par)));
  const double sigma = std::max(s.noise_sigma_px, options.min_noise_sigma_px);
  int worst = -1;  // first camera that fails the observability test
  if (K > 1) {
    Eigen::MatrixXd& Hf = H;
    JointFit(sp, groups, K, R).AddGaugePenalty(Phi, &Hf);
    const int nPhi = R * J;
    const Eigen::LLT<Eigen::MatrixXd> llt(Hf.topLeftCorner(nPhi, nPhi));
    const Eigen::MatrixXd X = llt.info() == Eigen::Success ? Eigen::MatrixXd(llt.solve(Hf.topRightCorner(nPhi, K - 1)))
                                                           : Eigen::MatrixXd::Constant(nPhi, K - 1, NAN);
    Eigen::MatrixXd Sd = Hf.bottomRightCorner(K - 1, K - 1) - Hf.bottomLeftCorner(K - 1, nPhi) * X;
    Sd = 0.5 * (Sd + Sd.transpose());
    const linalg::SymmetricEigen eig = linalg::SymmetricEig(Sd, true);
    Eigen::VectorXd var = Eigen::VectorXd::Constant(K - 1, std::numeric_limits<double>::infinity());
    const double lmax = eig.ok ? eig.values.cwiseAbs().maxCoeff() : 0.0;
    if (eig.ok && X.allFinite() && lmax > 0 && eig.values.minCoeff() > 1e-14 * lmax) {
      const Eigen::MatrixXd Sinv = eig.vectors * eig.values.cwiseInverse().asDiagonal() * eig.vectors.transpose();
      var = Sinv.diagonal();
    }
    for (int k = 1; k < K; ++k) {
      auto& cs = s.cameras[static_cast<std::size_t>(k)];
      const double v = var[k - 1];
      const bool finite = std::isfinite(v) && v > 0;
      cs.std_us = finite ? sigma * std::sqrt(v) * 1e6 : std::numeric_limits<double>::infinity();
      cs.observability = finite && Nk[k] > 0 ? std::min(1.0, 1.0 / (Nk[k] * v)) : 0.0;
      if (worst < 0 && (cs.observability < options.min_observability || !(cs.std_us <= options.max_std_us)))
        worst = k;
    }
  }
  s.total_ms = MsSince(t_start);
  if (!d.allFinite()) return fail(TimeOffsetStatus::kNumericalFailure, "non-finite offsets");
  if (worst >= 0) {
    const auto& cs = s.cameras[static_cast<std::size_t>(worst)];
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "camera '%s': observability %.2g, std %.3g us: the motion's subspace is (nearly) invariant under "
                  "time shifts over the window (docs/math.md §D.2)",
                  cs.id.c_str(), cs.observability, cs.std_us);
    return fail(TimeOffsetStatus::kOffsetsUnobservable, buf);
  }
  if (!converged)
    return fail(TimeOffsetStatus::kNoConvergence, "the offsets did not converge within " +
                                                      std::to_string(s.iterations) + " iterations");
  if (out_of_range)
    return fail(TimeOffsetStatus::kOffsetOutOfRange,
                "camera '" + out_of_range_camera + "': the best offset lies at the bound of +-" +
                    std::to_string(static_cast<long long>(options.max_offset_us)) + " us relative to '" +
                    problem.cameras[0].id + "'");
  for (int k = 1; k < K; ++k) {
    if (std::abs(d[k]) >= max_d) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "camera '%s': offset %.1f us reaches the bound of +-%.0f us",
                    problem.cameras[static_cast<std::size_t>(k)].id.c_str(), d[k] * 1e6, options.max_offset_us);
      return fail(TimeOffsetStatus::kOffsetOutOfRange, buf);
    }
  }
  s.status = TimeOffsetStatus::kOk;
  s.message.clear();
  return true;
}

}  // namespace rigrecon::timesync
