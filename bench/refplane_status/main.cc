// refplane_status: does the status of the reference-plane solver track its accuracy (docs/math.md §B.11)?
//   build/bench/refplane-status [--seeds 50] [--sigmas 0.5,1,2] [--trials-out FILE.tsv]
// For each set-up (the paper's CIR and TRA cube sequences with noise on all points, random views with missing
// data, band visibility, and a near-critical control) and pixel noise sigma, solves `--seeds` noisy scenes with
// the default options and scores the 3-D error after the projective alignment of §B.9 (RMS over points and
// centres / RMS spread of the truth). "Poor" = 3-D error > 3x the median of that set-up and sigma. Prints the
// confusion table of status ILL_CONDITIONED against "poor" (false-alarm rate = ILL among the not poor, miss
// rate = OK among the poor), the predicted/actual error ratio, and for TRA at 1 px the refinement from the
// linear result against the refinement started at the truth (same data, same cost).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>

#include "refplane/refplane_alignment.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_scene.h"
#include "refplane/refplane_solver.h"

namespace rr = rigrecon::refplane;

namespace {

struct SetUp {
  std::string name;
  std::function<rr::Scene(double sigma, uint64_t seed)> make;
};

std::vector<SetUp> SetUps() {
  std::vector<SetUp> s;
  for (auto [name, seq] : {std::pair{"CIR", rr::PaperSequence::kCircle}, std::pair{"TRA", rr::PaperSequence::kTranslation}}) {
    s.push_back({name, [seq](double sigma, uint64_t seed) {
                   rr::PaperSceneOptions o;
                   o.sequence = seq;
                   o.noise_px = sigma;
                   o.seed = seed;
                   return rr::PaperCubeScene(o);
                 }});
  }
  s.push_back({"random, 30 % missing", [](double sigma, uint64_t seed) {
                 rr::RandomSceneOptions o;
                 o.num_points = 30;
                 o.num_views = 8;
                 o.visibility = rr::Visibility::kMissing;
                 o.noise_px = sigma;
                 o.seed = seed;
                 return rr::RandomScene(o);
               }});
  s.push_back({"random, band of 5 of 12 views", [](double sigma, uint64_t seed) {
                 rr::RandomSceneOptions o;
                 o.num_points = 40;
                 o.num_views = 12;
                 o.visibility = rr::Visibility::kBand;
                 o.noise_px = sigma;
                 o.seed = seed;
                 return rr::RandomScene(o);
               }});
  return s;
}

double Error3d(const rr::Scene& s, const rr::RefPlaneResult& r) {
  std::vector<Eigen::Vector4d> ep;
  std::vector<Eigen::Vector3d> tp, ec, tc;
  for (const auto& [id, x] : r.points) {
    ep.push_back(x.homogeneous());
    tp.push_back(s.points.at(id));
  }
  for (const auto& [id, x] : r.plane_points) {
    ep.push_back((Eigen::Vector4d() << x, 0.0).finished());
    tp.push_back(s.points.at(id));
  }
  for (const rr::ViewResult& v : r.views) {
    ec.push_back(v.center);
    tc.push_back(s.cameras[v.input_index].center_world);
  }
  const rr::AlignmentError e = rr::AlignProjective(ep, tp, ec, tc);
  return e.ok ? std::hypot(e.points_rel * std::sqrt(e.num_points), e.centers_rel * std::sqrt(e.num_centers)) /
                    std::sqrt(e.num_points + e.num_centers)
              : NAN;
}

// The refinement started at the truth: the true cameras and points, the reference points fixed at their true
// positions (the same cost as the refinement of the linear result, whose reference is fixed at the canonical
// basis: the two differ by a projective change of frame).
rr::RefPlaneResult TruthResult(const rr::Scene& s, const rr::RefPlaneResult& linear) {
  rr::RefPlaneResult t = linear;
  t.points.clear();
  t.plane_points.clear();
  for (const auto& [id, x] : linear.points) t.points[id] = s.points.at(id);
  for (const auto& [id, x] : linear.plane_points) t.points[id] = s.points.at(id);
  for (rr::ViewResult& v : t.views) {
    v.P = s.cameras[v.input_index].P();
    v.center = s.cameras[v.input_index].center_world;
  }
  t.status = rr::Status::kOk;
  return t;
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"refplane status against accuracy (docs/math.md B.11)"};
  int seeds = 50;
  std::vector<double> sigmas = {0.5, 1.0, 2.0};
  std::string trials_out;
  app.add_option("--seeds", seeds, "noise seeds per set-up and sigma");
  app.add_option("--sigmas", sigmas, "pixel noise levels")->delimiter(',');
  app.add_option("--trials-out", trials_out, "write every trial as TSV");
  CLI11_PARSE(app, argc, argv);
  std::ofstream tsv;
  if (!trials_out.empty()) {
    tsv.open(trials_out);
    tsv << "setup\tsigma\tseed\tstatus\terror3d\tpredicted\tsigma_est\tsv_ratio\n";
  }
  std::printf("| set-up | sigma px | trials | median 3-D error | poor (> 3x median) | ILL | false alarms | misses | "
              "false-alarm rate | miss rate | legacy gate (sigma5/sigma4 < 3): false alarms / misses | "
              "actual / predicted error (5 %%, 50 %%, 95 %%) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const SetUp& su : SetUps()) {
    for (double sigma : sigmas) {
      std::vector<double> err, pred, ratio, ratio_ap;
      std::vector<bool> ill;
      for (int k = 0; k < seeds; ++k) {
        const uint64_t seed = 1000 + 7919 * k;
        const rr::Scene s = su.make(sigma, seed);
        const rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference);
        const double e3 = r.views.empty() ? NAN : Error3d(s, r);
        if (tsv) {
          tsv << su.name << "\t" << sigma << "\t" << seed << "\t" << r.status_name() << "\t" << e3 << "\t"
              << r.predicted_error << "\t" << r.sigma_px << "\t" << r.singular_value_ratio << "\n";
        }
        if (!std::isfinite(e3)) {
          std::fprintf(stderr, "%s sigma %g seed %llu: %s %s\n", su.name.c_str(), sigma,
                       static_cast<unsigned long long>(seed), r.status_name(), r.message.c_str());
          continue;
        }
        err.push_back(e3);
        pred.push_back(r.predicted_error);
        ratio.push_back(r.singular_value_ratio);
        ill.push_back(r.status != rr::Status::kOk);
        if (r.predicted_error > 0) ratio_ap.push_back(e3 / r.predicted_error);
      }
      const double med = Median(err);
      int poor = 0, nill = 0, fa = 0, miss = 0, lfa = 0, lmiss = 0;
      for (size_t k = 0; k < err.size(); ++k) {
        const bool p = err[k] > 3 * med;
        const bool legacy = ratio[k] < 3;
        poor += p;
        nill += ill[k];
        fa += ill[k] && !p;
        miss += !ill[k] && p;
        lfa += legacy && !p;
        lmiss += !legacy && p;
      }
      const int good = static_cast<int>(err.size()) - poor;
      auto rate = [](int a, int b) { return b > 0 ? 100.0 * a / b : 0.0; };
      std::printf("| %s | %g | %zu | %.4f | %d | %d | %d | %d | %.1f %% | %s | %d / %d | %.2f, %.2f, %.2f |\n",
                  su.name.c_str(), sigma, err.size(), med, poor, nill, fa, miss, rate(fa, good),
                  poor > 0 ? (std::to_string(rate(miss, poor)).substr(0, 5) + " %").c_str() : "- (none poor)", lfa,
                  lmiss, Quantile(ratio_ap, 0.05), Median(ratio_ap), Quantile(ratio_ap, 0.95));
      std::fflush(stdout);
    }
  }

  // TRA, 1 px: status and --refine against the refinement started at the truth.
  std::printf("\nTRA, sigma 1 px, %d seeds: linear status, refined status, refined RMS / RMS of the refinement "
              "started at the truth (non-reference observations)\n\n", seeds);
  std::vector<double> rel;
  int ok_linear = 0, ok_refined = 0;
  for (int k = 0; k < seeds; ++k) {
    rr::PaperSceneOptions po;
    po.sequence = rr::PaperSequence::kTranslation;
    po.noise_px = 1.0;
    po.seed = 1000 + 7919 * k;
    const rr::Scene s = rr::PaperCubeScene(po);
    rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference);
    ok_linear += r.ok();
    rr::RefPlaneResult truth = TruthResult(s, r);
    rr::RefineRefPlane(s.views, &r);
    ok_refined += r.ok();
    const rr::RefineSummary st = rr::RefineRefPlane(s.views, &truth);
    rel.push_back(r.rms_px / st.rms_after_px);
  }
  std::printf("| linear OK | refined OK | refined / from-truth RMS: median | 95 %% | max |\n|---|---|---|---|---|\n"
              "| %d / %d | %d / %d | %.5f | %.5f | %.5f |\n", ok_linear, seeds, ok_refined, seeds, Median(rel),
              Quantile(rel, 0.95), *std::max_element(rel.begin(), rel.end()));
  return 0;
}
