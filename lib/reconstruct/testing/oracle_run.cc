#include "reconstruct/testing/oracle_run.h"

#include "bus/router.h"

namespace rigrecon::reconstruct::testing {

std::vector<Event> ToEvents(const std::vector<LogEvent>& in) {
  std::vector<Event> out;
  out.reserve(in.size());
  for (const auto& e : in) out.push_back({e.timestamp, e.channel, e.data});
  return out;
}

std::unique_ptr<OracleRun> RunWithOracle(const SyntheticRig& rig, const config::RigConfig& cfg,
                                         const std::vector<Event>& events, ReconstructorOptions opt) {
  auto run = std::make_unique<OracleRun>();
  OracleSolver oracle(&rig);
  int64_t now = 0;
  bus::MessageRouter router;
  opt.deterministic = true;
  Reconstructor rec(cfg, opt, &oracle, nullptr, &run->sink, [&now] { return now; });
  rec.Attach(&router);
  ReplayEvents(events, &router, &rec, &now);
  run->estimate = rec.RigEstimate();
  run->stats = rec.stats();
  run->rejects = router.counters().Snapshot(false);
  return run;
}

}  // namespace rigrecon::reconstruct::testing
