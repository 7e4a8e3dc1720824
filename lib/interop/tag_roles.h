// Which tags the planar solver uses (docs/formats.md, observations "tags"): the object's. Chosen, first given
// wins, by --object-ids, by the rig YAML's tags.object_ids (--config), by the observations file's
// "tags".object_ids; without any, every tag (and the solver is told so).
#pragma once

#include <set>
#include <string>

#include <CLI/CLI.hpp>

#include "config/rig_config.h"
#include "interop/detections.h"
#include "io/observations.h"

namespace rigrecon::interop {

// Keeps only points "<tag>:<k>" of the given tags (frames left without points are dropped).
io::Observations KeepTags(const io::Observations& obs, const std::set<int>& tags);
// "0,1,2" or "0-5,9" -> ids; throws InputError naming the bad element.
std::set<int> ParseIdList(const std::string& text, const std::string& what);

// The rig YAML's synchroniser settings (reconstruct.period_us, sync_tolerance_us, cameras' clock_offset_us).
SyncSettings SyncSettingsOf(const config::RigConfig& rig);

// The command-line input of a batch solver: --in FILE (any format of LoadObservationsAnyFormat), --config
// RIG.yaml (tag roles, channel names for a log), --object-ids LIST.
struct SolveInput {
  std::string in, config, object_ids;
  // Detections keep every camera's own frame times (no resampling onto a common grid): the time-offset estimate
  // needs the raw samples (docs/math.md §D.2, "the trap"), and cameras further off than the tolerance would not
  // be resampled together at all.
  bool raw_times = false;
};
void AddSolveInputOptions(CLI::App* cmd, SolveInput* input);
// Reads the input; with `object_only`, keeps the object tags as above. `note` (optional) says what was chosen.
io::Observations LoadSolveInput(const SolveInput& input, bool object_only, std::string* note = nullptr);

}  // namespace rigrecon::interop
