#include "reconstruct/solver_inputs.h"

#include <algorithm>
#include <iterator>

namespace rigrecon::reconstruct {
namespace {

io::CameraInfo CameraInfoOf(const std::string& id, const WindowContext& context) {
  io::CameraInfo info;
  info.id = id;
  auto size = context.image_size.find(id);
  if (size != context.image_size.end()) std::tie(info.width, info.height) = size->second;
  return info;
}

const sync::SyncedFrame& At(const std::deque<sync::SyncedFrame>& history, int i) {
  return history[static_cast<std::size_t>(i)];
}

}  // namespace

int TagOf(const std::string& point_id) {
  const auto colon = point_id.find(':');
  try {
    return std::stoi(point_id.substr(0, colon));
  } catch (...) {
    return -1;
  }
}

WindowContext MakeWindowContext(const config::RigConfig& rig) {
  WindowContext c;
  for (const auto& cam : rig.cameras) c.camera_ids.push_back(cam.id);
  c.object_tags.insert(rig.tags.object_ids.begin(), rig.tags.object_ids.end());
  c.static_tags.insert(rig.tags.world_ids.begin(), rig.tags.world_ids.end());
  if (rig.tags.reference_id) c.static_tags.insert(*rig.tags.reference_id);
  return c;
}

sync::PointMap RolePoints(const tag_frame_t& frame, const WindowContext& context) {
  sync::PointMap points;
  for (const tag_detection_t& d : frame.detections) {
    if (context.object_tags.count(d.id) == 0 && context.static_tags.count(d.id) == 0) continue;
    for (int c = 0; c < 4; ++c) points[sync::PointId(d.id, c)] = Eigen::Vector2d(d.corners[c][0], d.corners[c][1]);
    points[sync::PointId(d.id, -1)] = Eigen::Vector2d(d.center[0], d.center[1]);
  }
  return points;
}

sync::SyncOptions MakeSyncOptions(const config::RigConfig& rig) {
  sync::SyncOptions s;
  for (const auto& c : rig.cameras) {
    s.cameras.push_back(c.id);
    s.clock_offset_us[c.id] = c.clock_offset_us;
  }
  s.period_us = rig.reconstruct.period_us;
  s.tolerance_us = rig.reconstruct.sync_tolerance_us;
  s.max_buffer_frames = rig.reconstruct.max_buffer_frames;
  s.max_delay_us = rig.reconstruct.sync_max_delay_us;
  return s;
}

planar::PlanarPipelineOptions WindowPlanarOptions(const config::ReconstructConfig& r) {
  planar::PlanarPipelineOptions o = planar::RealTimePipelineOptions();
  o.refine = r.refine;
  o.refinement.max_iterations = r.solver.planar_max_iterations;
  o.refinement.function_tolerance = r.solver.planar_function_tolerance;
  o.refinement.parameter_tolerance = r.solver.planar_parameter_tolerance;
  return o;
}

PlanarInput PlanarObservations(const std::deque<sync::SyncedFrame>& history, const std::vector<int>& keyframes,
                               const WindowContext& context) {
  PlanarInput in;
  for (std::size_t k = 0; k < context.camera_ids.size(); ++k) {
    // The object points this camera sees in every keyframe: the first keyframe's object points, then those of
    // them every later keyframe has (the maps are sorted by id, so `common` stays sorted).
    std::optional<std::vector<std::string>> common;
    for (int i : keyframes) {
      const sync::PointMap& points = At(history, i).points[k];
      if (!common) {
        common.emplace();
        for (const auto& [id, x] : points)
          if (context.object_tags.count(TagOf(id))) common->push_back(id);
      } else {
        std::erase_if(*common, [&](const std::string& id) { return points.find(id) == points.end(); });
      }
      if (common->empty()) break;
    }
    if (!common || common->empty()) {
      in.missing.push_back(context.camera_ids[k]);
      continue;
    }
    in.obs.cameras.push_back(CameraInfoOf(context.camera_ids[k], context));
    for (int i : keyframes) {
      const sync::SyncedFrame& f = At(history, i);
      io::ObservationFrame of;
      of.utime = f.utime;
      of.camera = context.camera_ids[k];
      for (const std::string& id : *common) of.points.emplace_hint(of.points.end(), id, f.points[k].at(id));
      in.obs.frames.push_back(std::move(of));
    }
  }
  for (int i : keyframes) in.key_utimes.push_back(At(history, i).utime);
  return in;
}

std::optional<planar::PlanarMotionSolution> WarmStartFromRig(const RigModel& rig,
                                                             const std::deque<sync::SyncedFrame>& history,
                                                             const std::vector<int>& keyframes,
                                                             const WindowContext& context) {
  if (rig.empty()) return std::nullopt;
  planar::PlanarMotionSolution init;  // axis e3: the rig frame is an axis frame (continuity.h)
  const auto F = static_cast<Eigen::Index>(keyframes.size());
  init.angle.resize(F);
  init.t.resize(2, F);
  for (Eigen::Index j = 0; j < F; ++j) {
    const sync::SyncedFrame& f = At(history, keyframes[static_cast<std::size_t>(j)]);
    // From the current rig estimate (the trajectory's poses were computed with the estimate of their time).
    const std::optional<FramePose> pose = PoseFromCameras(rig, context.camera_ids, f.points, f.utime);
    if (!pose) return std::nullopt;
    init.utimes.push_back(f.utime);
    init.angle[j] = pose->angle;
    init.t.col(j) = pose->t;
  }
  for (const auto& [id, c] : rig.cameras) init.cameras.push_back(c);
  return init;
}

RefplaneInput RefplaneObservations(const std::deque<sync::SyncedFrame>& history, const std::vector<int>& keyframes,
                                   const WindowContext& context, int reference_tag, int max_object_frames) {
  RefplaneInput in;
  for (int c = 0; c < 4; ++c) in.reference.push_back(sync::PointId(reference_tag, c));
  // Object points at a few keyframes spread over the window (distinct 3-D points "<id>@<utime>").
  std::vector<int> object_frames;
  const int n = static_cast<int>(keyframes.size());
  const int m = std::min(n, max_object_frames);
  for (int j = 0; j < m; ++j) {
    object_frames.push_back(keyframes[static_cast<std::size_t>(m == 1 ? n - 1 : j * (n - 1) / (m - 1))]);
  }
  for (std::size_t k = 0; k < context.camera_ids.size(); ++k) {
    // Static tags: mean over the keyframes that see them.
    std::map<std::string, std::pair<Eigen::Vector2d, int>> sum;
    for (int i : keyframes) {
      for (const auto& [id, x] : At(history, i).points[k]) {
        if (!context.static_tags.count(TagOf(id))) continue;
        auto& s = sum[id];
        if (s.second == 0) s.first.setZero();
        s.first += x;
        ++s.second;
      }
    }
    io::ObservationFrame view;
    view.camera = context.camera_ids[k];
    view.utime = history.back().utime;
    for (const auto& [id, s] : sum) view.points[id] = s.first / s.second;
    bool has_reference = true;
    for (const auto& r : in.reference) has_reference = has_reference && view.points.count(r);
    if (!has_reference) continue;
    for (int i : object_frames) {
      const sync::SyncedFrame& f = At(history, i);
      for (const auto& [id, x] : f.points[k]) {
        if (context.object_tags.count(TagOf(id))) view.points[id + "@" + std::to_string(f.utime)] = x;
      }
    }
    in.obs.cameras.push_back(CameraInfoOf(view.camera, context));
    in.obs.frames.push_back(std::move(view));
  }
  return in;
}

bool UsePerspectiveWhereCalibrated(const config::RigConfig& rig, planar::PlanarPipelineOptions* options) {
  if (rig.cameras.empty()) return false;
  for (const auto& c : rig.cameras)
    if (!c.model) return false;
  options->camera_model = planar::PlanarCameraModel::kPerspective;
  for (const auto& c : rig.cameras) options->intrinsics[c.id] = *c.model;
  options->tag_size = rig.tags.object_tag_size;
  return true;
}

}  // namespace rigrecon::reconstruct
