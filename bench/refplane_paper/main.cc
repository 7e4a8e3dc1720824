// refplane_paper: Rother & Carlsson Sec 6.1 synthetic experiments as docs/math.md §C.3 / C.4 set them up.
//   build/bench/refplane-paper [--trials 6] [--results bench/RESULTS.md]
// Prints markdown tables; with --results replaces the "## refplane" section's paper part of that file.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>

#include "refplane/refplane_refinement.h"
#include "refplane/refplane_solver.h"
#include "refplane/refplane_scene.h"

namespace rr = rigrecon::refplane;

namespace {

// One method's figures on one scene: RMS reprojection error against the noisy observations and against the
// noise-free image points (the accuracy), both over the 26 cube points (px); NAN when the method failed.
struct Figures {
  double rms = NAN;
  double truth = NAN;
};

struct Method {
  std::string name;
  std::function<Figures(const rr::Scene&, bool perfect)> run;
  bool experiment = false;  // only with --experiments
};

bool IsCube(const std::string& id) { return id.rfind("cube:", 0) == 0; }

std::vector<std::string> CubeIds(const rr::Scene& s) {
  std::vector<std::string> ids;
  for (const auto& [id, x] : s.points)
    if (IsCube(id)) ids.push_back(id);
  return ids;
}

// RMS of the cube points under cameras P (P[j] for view j) and homogeneous points X against the noise-free
// projections of the scene's ground truth (same views, same points).
double TruthRms(const rr::Scene& s, const std::vector<Eigen::Matrix<double, 3, 4>>& P,
                const std::map<std::string, Eigen::Vector4d>& X) {
  double sum = 0;
  int cnt = 0;
  for (size_t j = 0; j < s.views.size() && j < P.size(); ++j) {
    for (const auto& [id, x] : s.views[j].points) {
      auto it = X.find(id);
      if (!IsCube(id) || it == X.end()) continue;
      const Eigen::Vector3d t = s.cameras[j].P() * s.points.at(id).homogeneous();
      const Eigen::Vector3d y = P[j] * it->second;
      sum += (y.head<2>() / y[2] - t.head<2>() / t[2]).squaredNorm();
      ++cnt;
    }
  }
  return cnt > 0 ? std::sqrt(sum / cnt) : static_cast<double>(NAN);
}

Figures Of(const rr::Scene& s, const rr::RefPlaneResult& r, double rms) {
  std::vector<Eigen::Matrix<double, 3, 4>> P(s.views.size(), Eigen::Matrix<double, 3, 4>::Zero());
  for (const rr::ViewResult& v : r.views) P[v.input_index] = v.P;
  std::map<std::string, Eigen::Vector4d> X;
  for (const auto& [id, x] : r.points) X[id] = x.homogeneous();
  for (const auto& [id, x] : r.plane_points) X[id] << x, 0.0;
  return {rms, TruthRms(s, P, X)};
}

rr::RefPlaneOptions Base() {
  rr::RefPlaneOptions o;
  o.max_predicted_error = std::numeric_limits<double>::infinity();  // report every trial (no status gate)
  return o;
}

Figures Rc(const rr::Scene& s, const rr::RefPlaneOptions& o) {
  const rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, o);
  return r.ok() ? Of(s, r, r.rms_px) : Figures{};
}

Figures St(const rr::Scene& s, bool all_points) {
  const rr::SturmTriggsResult st = rr::SturmTriggs(s.views);
  if (!st.ok) return {};
  return {all_points ? st.rms_px : rr::ReprojectionRms(st.P, st.X, s.views, CubeIds(s)), TruthRms(s, st.P, st.X)};
}

std::vector<Method> Methods() {
  std::vector<Method> m;
  m.push_back({"RC paper recipe (B + s_ij + exclusion)", [](const rr::Scene& s, bool) {
                 rr::RefPlaneOptions o = Base();
                 o.weighting = rr::Weighting::kUnitRays;
                 o.use_basis_normalization = true;
                 o.use_parallax_scales = true;
                 return Rc(s, o);
               }});
  m.push_back({"RC s_ij only", [](const rr::Scene& s, bool) {
                 rr::RefPlaneOptions o = Base();
                 o.weighting = rr::Weighting::kUnitRays;
                 o.use_parallax_scales = true;
                 return Rc(s, o);
               }});
  m.push_back({"RC unit rays (no B, no s_ij)", [](const rr::Scene& s, bool) {
                 rr::RefPlaneOptions o = Base();
                 o.weighting = rr::Weighting::kUnitRays;
                 return Rc(s, o);
               }});
  m.push_back({"RC re-weighted (ours, default)", [](const rr::Scene& s, bool) { return Rc(s, Base()); }});
  m.push_back({"RC re-weighted, unit-norm z instead of the depth constraint", [](const rr::Scene& s, bool) {
                 rr::RefPlaneOptions o = Base();
                 o.reweight_depth_constraint = false;
                 return Rc(s, o);
               }});
  for (int iters : {1, 3, 50}) {
    m.push_back({"experiment: RC re-weighted, " + std::to_string(iters) + " re-solve(s), tolerance 0",
                 [iters](const rr::Scene& s, bool) {
                   rr::RefPlaneOptions o = Base();
                   o.reweight_max_iterations = iters;
                   o.reweight_tolerance = 0;
                   return Rc(s, o);
                 },
                 true});
  }
  m.push_back({"experiment: RC whitened cross-product rows (Weighting::kWhitened)", [](const rr::Scene& s, bool) {
                 rr::RefPlaneOptions o = Base();
                 o.weighting = rr::Weighting::kWhitened;
                 return Rc(s, o);
               },
               true});
  m.push_back({"Sturm-Triggs (cube points)", [](const rr::Scene& s, bool) { return St(s, false); }});
  m.push_back({"Sturm-Triggs (all 30 points)", [](const rr::Scene& s, bool) { return St(s, true); }});
  m.push_back({"BA from RC re-weighted (cube points)", [](const rr::Scene& s, bool perfect) {
                 rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, Base());
                 if (!r.ok()) return Figures{};
                 rr::RefineOptions ro;
                 ro.refine_reference_points = !perfect;  // noisy basis: full ML over all 30 points
                 const rr::RefineSummary sum = rr::RefineRefPlane(s.views, &r, ro);
                 return Of(s, r, sum.rms_after_px);
               }});
  m.push_back({"BA from RC re-weighted (all 30 points)", [](const rr::Scene& s, bool perfect) {
                 rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, Base());
                 if (!r.ok()) return Figures{};
                 rr::RefineOptions ro;
                 ro.refine_reference_points = !perfect;
                 const rr::RefineSummary sum = rr::RefineRefPlane(s.views, &r, ro);
                 return Of(s, r, sum.rms_all_px);
               }});
  m.push_back({"experiment: BA as above, 1000 iterations, function tolerance 1e-16 (all 30 points)",
               [](const rr::Scene& s, bool perfect) {
                 rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, Base());
                 if (!r.ok()) return Figures{};
                 rr::RefineOptions ro;
                 ro.refine_reference_points = !perfect;
                 ro.max_iterations = 1000;
                 ro.function_tolerance = 1e-16;
                 const rr::RefineSummary sum = rr::RefineRefPlane(s.views, &r, ro);
                 return Of(s, r, sum.rms_all_px);
               },
               true});
  m.push_back({"BA keeping the basis, P_j = H_j [I, -Q_j] (ML of the exact-basis model)", [](const rr::Scene& s, bool) {
                 rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, Base());
                 if (!r.ok()) return Figures{};
                 rr::RefineOptions ro;
                 ro.keep_basis = true;
                 const rr::RefineSummary sum = rr::RefineRefPlane(s.views, &r, ro);
                 return Of(s, r, sum.rms_after_px);
               }});
  return m;
}

struct Stats {
  double sum = 0;
  int n = 0;
  int failed = 0;
  void Add(double v) {
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    } else {
      ++failed;
    }
  }
  double Mean() const { return n > 0 ? sum / n : NAN; }
};

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.3f", v);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"refplane_paper: Rother-Carlsson Sec 6.1 experiments (MATH C.3, C.4)"};
  int trials = 6;
  std::string results;
  std::string sigmas_text = "0,0.2,0.4,0.6,0.8,1.0,1.2,1.4,1.6,1.8,2.0,2.2,2.4,2.6,2.8,3.0";
  bool perfect_only = false, no_gap = false, experiments = false;
  app.add_option("--trials", trials, "trials per noise level (mean reported)");
  app.add_option("--sigmas", sigmas_text, "comma-separated noise levels (px)");
  app.add_option("--results", results, "write the tables into this markdown file (## refplane section)");
  app.add_flag("--perfect-only", perfect_only, "only the perfect-basis tables (for iterating)");
  app.add_flag("--no-gap", no_gap, "skip the cube-to-plane gap sweep (for iterating)");
  app.add_flag("--experiments", experiments, "also the rows marked 'experiment' (weighting variants)");
  CLI11_PARSE(app, argc, argv);
  std::vector<double> sigmas;
  {
    std::stringstream ss(sigmas_text);
    std::string item;
    while (std::getline(ss, item, ',')) sigmas.push_back(std::stod(item));
  }
  std::vector<Method> methods;
  for (Method& mm : Methods())
    if (experiments || !mm.experiment) methods.push_back(std::move(mm));
  std::ostringstream md;
  md << "### Sec 6.1 / MATH C.3: cube of 26 points, 8 views, K = diag(1000, 1000, 1), mean of " << trials
     << " trials, RMS reprojection px over the 26 cube points (unless the row says otherwise); in each cell the "
        "second figure is the accuracy: RMS over the cube points against their noise-free image points\n\n";
  for (bool perfect : {true, false}) {
    if (perfect_only && !perfect) continue;
    for (rr::PaperSequence seq : {rr::PaperSequence::kCircle, rr::PaperSequence::kTranslation}) {
      const char* sname = seq == rr::PaperSequence::kCircle ? "CIR" : "TRA";
      md << "#### " << sname << ", " << (perfect ? "perfect basis (no noise on the 4 reference points)" : "noise on all points")
         << "\n\n| method |";
      for (double s : sigmas) md << " " << s << " |";
      md << "\n|---|";
      for (size_t k = 0; k < sigmas.size(); ++k) md << "---|";
      md << "\n";
      std::vector<std::vector<Stats>> st(methods.size(), std::vector<Stats>(sigmas.size()));
      std::vector<std::vector<Stats>> tr(methods.size(), std::vector<Stats>(sigmas.size()));
      for (size_t si = 0; si < sigmas.size(); ++si) {
        for (int t = 0; t < trials; ++t) {
          rr::PaperSceneOptions po;
          po.sequence = seq;
          po.noise_px = sigmas[si];
          po.perfect_basis = perfect;
          po.seed = 1000 + 17 * t + static_cast<uint64_t>(si) * 131;
          const rr::Scene scene = rr::PaperCubeScene(po);
          for (size_t mi = 0; mi < methods.size(); ++mi) {
            const Figures f = methods[mi].run(scene, perfect);
            st[mi][si].Add(f.rms);
            tr[mi][si].Add(f.truth);
          }
        }
      }
      for (size_t mi = 0; mi < methods.size(); ++mi) {
        md << "| " << methods[mi].name << " |";
        for (size_t si = 0; si < sigmas.size(); ++si) {
          md << " " << Fmt(st[mi][si].Mean()) << " / " << Fmt(tr[mi][si].Mean());
          if (st[mi][si].failed > 0) md << " (" << st[mi][si].failed << " failed)";
          md << " |";
        }
        md << "\n";
      }
      md << "| ML expected, MATH C.3 formula (all 30 points, 11m + 3n - 15 parameters) |";
      for (double s : sigmas) md << " " << Fmt(rr::MlExpectedRms(s, 8, 30)) << " |";
      md << "\n| ML expected, exact-basis model (26 cube points, 3m + 3n - 4 parameters) |";
      for (double s : sigmas) md << " " << Fmt(rr::MlExpectedRmsExactBasis(s, 8, 26)) << " |";
      md << "\n\n";
      std::fprintf(stderr, "done %s %s\n", sname, perfect ? "perfect" : "noisy");
    }
  }
  if (!no_gap) {
  // C.4: cube-to-plane distance sweep (CIR, sigma = 1).
  md << "### Sec 6.1 Fig 7 / MATH C.4: cube-to-plane gap, CIR, sigma = 1 px, noise on all points, mean of " << trials
     << " trials (unit-ray cost as in the paper, then our default re-weighting)\n\n";
  md << "| gap | RMS no exclusion | sv ratio no excl. | RMS auto exclusion (Eq 17) | # excluded | RMS excl. + triangulated | "
        "RMS default (re-weighted, auto excl.) | sv ratio default |\n|---|---|---|---|---|---|---|---|\n";
  for (double gap : {0.0, 0.1, 0.25, 0.5, 1.0, 1.5, 2.0}) {
    Stats none, none_ratio, excl, nexcl, tri, def, def_ratio;
    for (int t = 0; t < trials; ++t) {
      rr::PaperSceneOptions po;
      po.cube_gap = gap;
      po.noise_px = 1.0;
      po.seed = 5000 + 31 * t;
      const rr::Scene s = rr::PaperCubeScene(po);
      rr::RefPlaneOptions o = Base();
      o.weighting = rr::Weighting::kUnitRays;
      o.near_plane = rr::NearPlaneMode::kNone;
      rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, o);
      none.Add(r.rms_px);
      none_ratio.Add(r.singular_value_ratio);
      o.near_plane = rr::NearPlaneMode::kIterative;
      o.near_plane_candidate_dis = 1.0;
      o.near_plane_max_excluded = 13;
      r = rr::SolveRefPlane(s.views, s.reference, o);
      excl.Add(r.rms_px);
      nexcl.Add(static_cast<double>(r.excluded_points.size()));
      o.off_plane = rr::OffPlaneReconstruction::kTriangulate;
      r = rr::SolveRefPlane(s.views, s.reference, o);
      tri.Add(r.rms_px);
      r = rr::SolveRefPlane(s.views, s.reference, Base());
      def.Add(r.rms_px);
      def_ratio.Add(r.singular_value_ratio);
    }
    md << "| " << gap << " | " << Fmt(none.Mean()) << " | " << Fmt(none_ratio.Mean()) << " | " << Fmt(excl.Mean()) << " | "
       << Fmt(nexcl.Mean()) << " | " << Fmt(tri.Mean()) << " | " << Fmt(def.Mean()) << " | " << Fmt(def_ratio.Mean())
       << " |\n";
  }
  md << "\n";
  }
  std::fputs(md.str().c_str(), stdout);
  if (!results.empty()) {
    // Replace the text between the markers (or append the section).
    std::string text;
    {
      std::ifstream in(results);
      std::stringstream ss;
      ss << in.rdbuf();
      text = ss.str();
    }
    const std::string begin = "<!-- refplane_paper begin -->", end = "<!-- refplane_paper end -->";
    const std::string block = begin + "\n" + md.str() + end;
    const auto b = text.find(begin), e = text.find(end);
    if (b != std::string::npos && e != std::string::npos) {
      text = text.substr(0, b) + block + text.substr(e + end.size());
    } else {
      if (text.find("## refplane") == std::string::npos) text += "\n## refplane\n\n";
      text += block + "\n";
    }
    std::ofstream out(results);
    out << text;
  }
  return 0;
}
