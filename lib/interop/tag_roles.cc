#include "interop/tag_roles.h"

#include <sstream>

#include "common/check.h"
#include "config/rig_config.h"
#include "interop/detections.h"

namespace rigrecon::interop {

io::Observations KeepTags(const io::Observations& obs, const std::set<int>& tags) {
  io::Observations out;
  out.cameras = obs.cameras;
  out.tags = obs.tags;
  for (const auto& f : obs.frames) {
    io::ObservationFrame kept{f.utime, f.camera, {}};
    for (const auto& [id, uv] : f.points) {
      const auto colon = id.find(':');
      try {
        if (colon != std::string::npos && tags.count(std::stoi(id.substr(0, colon)))) kept.points.emplace(id, uv);
      } catch (const std::logic_error&) {
        // a point id that names no tag: not an object tag's point
      }
    }
    if (!kept.points.empty()) out.frames.push_back(std::move(kept));
  }
  return out;
}

std::set<int> ParseIdList(const std::string& text, const std::string& what) {
  std::set<int> ids;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    try {
      const auto dash = item.find('-', 1);
      const std::string first = item.substr(0, dash), last = dash == std::string::npos ? first : item.substr(dash + 1);
      std::size_t used_a = 0, used_b = 0;
      const int a = std::stoi(first, &used_a), b = std::stoi(last, &used_b);
      if (used_a != first.size() || used_b != last.size() || a < 0 || b < a || b - a > 100000) {
        throw std::invalid_argument("");
      }
      for (int i = a; i <= b; ++i) ids.insert(i);
    } catch (const std::logic_error&) {
      throw InputError(what + ": '" + item + "' is not a tag id or range (e.g. 0-5,9)");
    }
  }
  if (ids.empty()) throw InputError(what + ": no tag ids");
  return ids;
}

SyncSettings SyncSettingsOf(const config::RigConfig& rig) {
  SyncSettings s;
  s.period_us = rig.reconstruct.period_us;
  s.tolerance_us = rig.reconstruct.sync_tolerance_us;
  for (const auto& c : rig.cameras) s.clock_offset_us[c.id] = c.clock_offset_us;
  return s;
}

void AddSolveInputOptions(CLI::App* cmd, SolveInput* input) {
  cmd->add_option("--in", input->in,
                  "observations JSON (rigrecon.observations/1), capture JSON lines (rigrecon-capture --json-out) or "
                  "an lcm-log (rigrecon-record)")
      ->required();
  cmd->add_option("--config", input->config, "rig YAML: its tags: section (object ids) and, for a log, channel names");
  cmd->add_option("--object-ids", input->object_ids, "tags on the moving object, e.g. 0-5 or 0,1,2 (wins over --config)");
}

io::Observations LoadSolveInput(const SolveInput& input, bool object_only, std::string* note) {
  std::optional<config::RigConfig> rig;
  bus::ChannelNames names;
  SyncSettings sync;
  if (!input.config.empty()) {
    rig = config::LoadRigConfig(input.config);
    names = {rig->lcm.channel_prefix, rig->lcm.channel_suffix};
    sync = SyncSettingsOf(*rig);
  }
  sync.resample = !input.raw_times;
  io::Observations obs = LoadObservationsAnyFormat(input.in, names, {}, sync);
  if (!object_only) return obs;
  std::set<int> ids;
  std::string from;
  if (!input.object_ids.empty()) {
    ids = ParseIdList(input.object_ids, "--object-ids");
    from = "--object-ids";
  } else if (rig && !rig->tags.object_ids.empty()) {
    ids.insert(rig->tags.object_ids.begin(), rig->tags.object_ids.end());
    from = "the rig YAML's tags.object_ids";
  } else if (obs.tags && !obs.tags->object_ids.empty()) {
    ids.insert(obs.tags->object_ids.begin(), obs.tags->object_ids.end());
    from = "the observations' tags.object_ids";
  }
  if (ids.empty()) {
    if (note) *note = "every tag is used (no --object-ids, --config or tags.object_ids: static tags would break the solve)";
    return obs;
  }
  io::Observations kept = KeepTags(obs, ids);
  if (kept.frames.empty()) throw InputError("no observations of the object tags (" + from + ")");
  if (note) *note = "object tags from " + from + ": " + std::to_string(ids.size()) + " tags";
  return kept;
}

}  // namespace rigrecon::interop
