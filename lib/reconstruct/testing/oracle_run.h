// Test support: one in-process run of the reconstruction service over recorded events, with the oracle planar
// solver of synthetic_rig.h, a deterministic clock (the replayed timestamps) and an in-memory sink. Shared by the
// service's tests so each of them states only its scenario.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "config/rig_config.h"
#include "planar/planar_pipeline.h"
#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct::testing {

struct OracleRun {
  MemorySink sink;
  planar::PlanarResult estimate;                            // Reconstructor::RigEstimate() after the last event
  ReconstructorStats stats;
  std::vector<std::pair<std::string, int64_t>> rejects;     // the router's reject counters (reason, count)
};

// The rig's log events as the replay path takes them.
std::vector<Event> ToEvents(const std::vector<LogEvent>& in);

// Replays `events` through a router into a Reconstructor (opt.deterministic forced on) driven by the oracle.
std::unique_ptr<OracleRun> RunWithOracle(const SyntheticRig& rig, const config::RigConfig& cfg,
                                         const std::vector<Event>& events, ReconstructorOptions opt = {});

}  // namespace rigrecon::reconstruct::testing
