// The names of the reference-plane solver's enums (refplane_solver.h), in a file of their own: the result
// reader (refplane_result_io.cc) needs them without the solver (its fuzz harness links only these two).
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

const char* StatusName(Status status) {
  switch (status) {
    case Status::kOk: return "OK";
    case Status::kTooFewViews: return "TOO_FEW_VIEWS";
    case Status::kTooFewPoints: return "TOO_FEW_POINTS";
    case Status::kMissingReference: return "MISSING_REFERENCE";
    case Status::kDegenerateReference: return "DEGENERATE_REFERENCE";
    case Status::kInsufficientVisibility: return "INSUFFICIENT_VISIBILITY";
    case Status::kCriticalConfiguration: return "CRITICAL_CONFIGURATION";
    case Status::kIllConditioned: return "ILL_CONDITIONED";
    case Status::kNumericalFailure: return "NUMERICAL_FAILURE";
    case Status::kNotConverged: return "NOT_CONVERGED";
  }
  return "UNKNOWN";
}

const char* RefineOutcomeName(RefineOutcome outcome) {
  switch (outcome) {
    case RefineOutcome::kNotRequested: return "not_requested";
    case RefineOutcome::kNotRefinable: return "not_refinable";
    case RefineOutcome::kConverged: return "converged";
    case RefineOutcome::kNotConverged: return "not_converged";
    case RefineOutcome::kWorse: return "worse";
    case RefineOutcome::kFailed: return "failed";
  }
  return "unknown";
}

std::string RefPlaneResult::BriefReport() const {
  std::ostringstream out;
  out << "refplane " << FrameKindName(frame_kind) << ": " << status_name();
  if (refine_outcome != RefineOutcome::kNotRequested)
    out << " (linear " << StatusName(linear_status) << ", refinement " << RefineOutcomeName(refine_outcome) << ")";
  out << ", views " << num_views_used << "/" << num_views_given << ", points " << num_points_used << "/" << num_points_given
      << ", observations " << num_observations_used << ", rms " << rms_px << " px, predicted 3-D error " << predicted_error
      << " (sigma " << sigma_px << " px" << (sigma_configured ? ", configured" : ", from residuals") << "), "
      << timings.total_ms << " ms";
  return out.str();
}

const char* SolverPathName(SolverPath path) {
  switch (path) {
    case SolverPath::kAuto: return "auto";
    case SolverPath::kDense: return "dense";
    case SolverPath::kSparse: return "sparse";
  }
  return "unknown";
}

const char* FrameKindName(FrameKind kind) { return kind == FrameKind::kMetric ? "metric" : "projective"; }

}  // namespace rigrecon::refplane
