// refplane_paper: Rother & Carlsson Sec 6.1 synthetic experiments as MATH.md C.3 / C.4 set them up.
//   build/bench/refplane-paper [--trials 6] [--results bench/RESULTS.md]
// Prints markdown tables; with --results replaces the "## refplane" section's paper part of that file.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "refplane/refinement.h"
#include "refplane/refplane_solver.h"
#include "refplane/scene.h"

namespace rr = rigrecon::refplane;

namespace {

struct Method {
  std::string name;
  std::function<double(const rr::Scene&, bool perfect)> run;  // RMS over the 26 cube points (px)
};

std::vector<std::string> CubeIds(const rr::Scene& s) {
  std::vector<std::string> ids;
  for (const auto& [id, x] : s.points)
    if (id.rfind("cube:", 0) == 0) ids.push_back(id);
  return ids;
}

rr::RefPlaneOptions Base() {
  rr::RefPlaneOptions o;
  o.min_singular_value_ratio = 0;  // report every trial, also the near-critical TRA ones
  return o;
}

double Rc(const rr::Scene& s, const rr::RefPlaneOptions& o) {
  const rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, o);
  return r.ok() ? r.rms_px : static_cast<double>(NAN);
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
  m.push_back({"Sturm-Triggs (cube points)", [](const rr::Scene& s, bool) {
                 const rr::SturmTriggsResult st = rr::SturmTriggs(s.views);
                 return st.ok ? rr::ReprojectionRms(st.P, st.X, s.views, CubeIds(s)) : static_cast<double>(NAN);
               }});
  m.push_back({"Sturm-Triggs (all 30 points)", [](const rr::Scene& s, bool) {
                 const rr::SturmTriggsResult st = rr::SturmTriggs(s.views);
                 return st.ok ? st.rms_px : static_cast<double>(NAN);
               }});
  m.push_back({"BA from RC re-weighted (cube points)", [](const rr::Scene& s, bool perfect) {
                 rr::RefPlaneResult r = rr::SolveRefPlane(s.views, s.reference, Base());
                 if (!r.ok()) return static_cast<double>(NAN);
                 rr::RefineOptions ro;
                 ro.refine_reference_points = !perfect;  // noisy basis: full ML over all 30 points
                 const rr::RefineSummary sum = rr::RefineRefPlane(s.views, &r, ro);
                 return sum.rms_after_px;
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
  app.add_option("--trials", trials, "trials per noise level (mean reported)");
  app.add_option("--sigmas", sigmas_text, "comma-separated noise levels (px)");
  app.add_option("--results", results, "write the tables into this markdown file (## refplane section)");
  CLI11_PARSE(app, argc, argv);
  std::vector<double> sigmas;
  {
    std::stringstream ss(sigmas_text);
    std::string item;
    while (std::getline(ss, item, ',')) sigmas.push_back(std::stod(item));
  }
  const std::vector<Method> methods = Methods();
  std::ostringstream md;
  md << "### Sec 6.1 / MATH C.3: cube of 26 points, 8 views, K = diag(1000, 1000, 1), mean of " << trials
     << " trials, RMS reprojection px over the 26 cube points\n\n";
  for (bool perfect : {true, false}) {
    for (rr::PaperSequence seq : {rr::PaperSequence::kCircle, rr::PaperSequence::kTranslation}) {
      const char* sname = seq == rr::PaperSequence::kCircle ? "CIR" : "TRA";
      md << "#### " << sname << ", " << (perfect ? "perfect basis (no noise on the 4 reference points)" : "noise on all points")
         << "\n\n| method |";
      for (double s : sigmas) md << " " << s << " |";
      md << "\n|---|";
      for (size_t k = 0; k < sigmas.size(); ++k) md << "---|";
      md << "\n";
      std::vector<std::vector<Stats>> st(methods.size(), std::vector<Stats>(sigmas.size()));
      for (size_t si = 0; si < sigmas.size(); ++si) {
        for (int t = 0; t < trials; ++t) {
          rr::PaperSceneOptions po;
          po.sequence = seq;
          po.noise_px = sigmas[si];
          po.perfect_basis = perfect;
          po.seed = 1000 + 17 * t + static_cast<uint64_t>(si) * 131;
          const rr::Scene scene = rr::PaperCubeScene(po);
          for (size_t mi = 0; mi < methods.size(); ++mi) st[mi][si].Add(methods[mi].run(scene, perfect));
        }
      }
      for (size_t mi = 0; mi < methods.size(); ++mi) {
        md << "| " << methods[mi].name << " |";
        for (size_t si = 0; si < sigmas.size(); ++si) {
          md << " " << Fmt(st[mi][si].Mean());
          if (st[mi][si].failed > 0) md << " (" << st[mi][si].failed << " failed)";
          md << " |";
        }
        md << "\n";
      }
      md << "| ML expected, MATH C.3 formula (n = 30) |";
      for (double s : sigmas) md << " " << Fmt(rr::MlExpectedRms(s, 8, 30)) << " |";
      md << "\n\n";
      std::fprintf(stderr, "done %s %s\n", sname, perfect ? "perfect" : "noisy");
    }
  }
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
