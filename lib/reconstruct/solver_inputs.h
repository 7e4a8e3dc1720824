// What the service hands the two solvers for one window (docs/architecture.md §1, stage 4), built from the
// sliding window's history: the planar solver's observations (object tags only, per camera only the points
// seen in every keyframe), its warm start from the accumulated rig estimate, and the reference-plane solver's
// views (static tags averaged over the keyframes, object points of a few keyframes as distinct 3-D points).
// Pure functions of their arguments (tested in solver_inputs_test.cc).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "config/rig_config.h"
#include "io/observations.h"
#include "planar/planar_pipeline.h"
#include "planar/planar_solver.h"
#include "reconstruct/continuity.h"
#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

// Which tags play which role (rig YAML tags:), and the newest image size per camera.
struct WindowContext {
  std::vector<std::string> camera_ids;                     // SyncedFrame::points order
  std::set<int> object_tags;                               // planar solver
  std::set<int> static_tags;                               // world and reference tags: reference-plane solver
  std::map<std::string, std::pair<int, int>> image_size;   // camera -> (width, height), px
};

// The rig YAML's camera order and tag roles (image sizes are filled in as frames arrive).
WindowContext MakeWindowContext(const config::RigConfig& rig);
// A tag frame's points as the synchroniser takes them: the 4 corners and the centre of every tag that has a role
// (object, world or reference tag); other tags are left out.
sync::PointMap RolePoints(const tag_frame_t& frame, const WindowContext& context);
// The service's synchroniser settings (reconstruct.* sync keys, cameras' clock offsets) and every window's planar
// pipeline settings (the real-time pipeline with reconstruct.refine and reconstruct.solver.planar_*).
sync::SyncOptions MakeSyncOptions(const config::RigConfig& rig);
planar::PlanarPipelineOptions WindowPlanarOptions(const config::ReconstructConfig& r);

// The tag id of a point id "<tag>:<k>" (-1 if it has none).
int TagOf(const std::string& point_id);

struct PlanarInput {
  io::Observations obs;              // one frame per (keyframe, camera), utime = the keyframe's grid time
  std::vector<int64_t> key_utimes;   // µs, rig clock, the keyframes' grid times
  std::vector<std::string> missing;  // cameras without an object point seen in every keyframe
};
// `keyframes`: indices into `history`, ascending.
PlanarInput PlanarObservations(const std::deque<sync::SyncedFrame>& history, const std::vector<int>& keyframes,
                               const WindowContext& context);

// planar::PlanarPipelineOptions::initial from the rig estimate: its cameras and a pose per keyframe from them
// (PoseFromCameras). nullopt when the rig is empty or some keyframe has no pose.
std::optional<planar::PlanarMotionSolution> WarmStartFromRig(const RigModel& rig, const std::deque<sync::SyncedFrame>& history,
                                               const std::vector<int>& keyframes, const WindowContext& context);

// The perspective model for the windows (docs/math.md §D.3) when the rig YAML gives intrinsics for every camera
// (config::CameraConfig::model): camera_model, every camera's intrinsics and the object tags' size
// (tags.object_tag_size, metric units) into `options`; the warm start then refines the rig's perspective cameras. Leaves
// `options` affine otherwise. Returns whether it switched.
bool UsePerspectiveWhereCalibrated(const config::RigConfig& rig, planar::PlanarPipelineOptions* options);

struct RefplaneInput {
  io::Observations obs;                // one view per camera that sees the whole reference tag
  std::vector<std::string> reference;  // the reference tag's 4 corner ids
};
// Static tags: mean over the keyframes that see them; object points of at most `max_object_frames` keyframes
// spread over the window, named "<id>@<utime>" (distinct 3-D points). View utime = the newest frame's.
RefplaneInput RefplaneObservations(const std::deque<sync::SyncedFrame>& history, const std::vector<int>& keyframes,
                                   const WindowContext& context, int reference_tag, int max_object_frames);

}  // namespace rigrecon::reconstruct
