// Detections from elsewhere into rigrecon's observations (docs/formats.md, "Importing detections"):
//   - the capture daemon's JSON lines (`rigrecon-capture --json-out`), one tag_frame_t per line;
//   - an lcm-log of the rig (`rigrecon-record`), read through the validating router of lib/bus (SafeDecode +
//     TagFrameValidator: a malformed message is counted and skipped, never decoded blindly);
//   - apriltag_ros / TagSLAM-style detection files: CSV (a header row naming the columns) or JSON, one row or
//     object per tag sighting: frame time, camera, tag id, 4 corners in libapriltag's order.
// All of them become tag_frame_t first (one representation), then observations: point "<id>:<k>" for corner k,
// "<id>:c" for the centre. Bad input throws InputError naming the line / element (the file once).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bus/channels.h"
#include "io/observations.h"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::interop {

// Capture daemon JSON lines ("camera", "seq", "utime", "source", "detections": [{"id", "hamming", "margin",
// "center", "corners"}]). `what` names the input in messages.
std::vector<tag_frame_t> ParseCaptureJsonLines(const std::string& text, const std::string& what);

struct LogReadSummary {
  int64_t events = 0;     // log events read
  int64_t accepted = 0;   // tag frames accepted
  int64_t rejected = 0;   // tag-channel events rejected by the router (malformed, invalid)
};
// The TAGS_ channels of an lcm-log (channel names of `names`), through bus::MessageRouter.
std::vector<tag_frame_t> ReadLcmLogTagFrames(const std::string& path, const bus::ChannelNames& names,
                                             LogReadSummary* summary = nullptr);

struct ForeignOptions {
  double pixel_offset = 0.0;  // px added to every coordinate (0.5 for corners in OpenCV's convention)
  double time_scale_us = 0;   // µs per unit of the time column; 0 = guess (float seconds -> 1e6, integers as µs)
  int width = 0, height = 0;  // image size to record (the files rarely carry it); 0 = unknown
};
// apriltag_ros / TagSLAM-style detections: CSV with a header (time|stamp|utime|t, camera|camera_id|frame_id,
// tag_id|id, x0 y0 x1 y1 x2 y2 x3 y3 [cx cy]) or JSON (an array, or {"detections": [...]}, of objects with
// "time"/"stamp" (number or {"sec"/"secs", "nanosec"/"nsecs"}), "camera"/"frame_id", and either "id" +
// "corners" per object or "detections": [{"id", "corners", ["center"]}] per frame).
std::vector<tag_frame_t> ParseForeignDetections(const std::string& text, const std::string& what,
                                                const ForeignOptions& options = {});

// One observation frame per tag_frame_t, cameras in order of appearance (image size from the frames if known).
io::Observations TagFramesToObservations(const std::vector<tag_frame_t>& frames);

// Cameras that are not triggered together see the object at different times, and the planar solver pairs
// frames by identical time. This resamples every camera's points on one common grid with lib/sync's
// FrameSynchronizer (as the live service does): grid period, tolerance and clock offsets from `rig` when given,
// otherwise the median frame interval of the data, 1.2 periods, no offsets. Frames already at common times
// (every camera at every utime) are returned unchanged.
struct SyncSettings {
  int64_t period_us = 0;      // 0: the median frame interval of the data
  int64_t tolerance_us = 0;   // 0: 1.2 periods
  std::map<std::string, int64_t> clock_offset_us;
  // false: every camera keeps its own frame times (no resampling; rigrecon-solve --estimate-time-offsets wants the
  // raw samples, and so does a comparison of detections with exact points).
  bool resample = true;
};
io::Observations ResampleToCommonTimes(const io::Observations& obs, const SyncSettings& settings = {});


}  // namespace rigrecon::interop

namespace rigrecon::interop {

// rigrecon-import: a detections file of another tool (or of ours) -> observations with tag roles.
struct ImportOptions {
  std::string format = "auto";     // auto | csv | json (apriltag_ros / TagSLAM-style) | capture | lcm | observations
  std::string pixel_origin = "apriltag";  // apriltag (rigrecon's convention) | opencv (centre of pixel 0 at 0, +0.5)
  ForeignOptions foreign;          // time scale, image size (pixel_offset is set from pixel_origin)
  bus::ChannelNames names;         // lcm: the rig's channel names
  std::optional<io::TagRoles> tags;  // written into the observations when given
  SyncSettings sync;               // resampling of unsynchronised cameras (--config: the rig's)
};
io::Observations ImportDetectionsFile(const std::string& path, const ImportOptions& options);

// What a file holds, by content: "lcm" (event magic), "observations", "capture" (JSON lines), "json" or "csv"
// (foreign detections).
std::string DetectInputFormat(const std::string& path);
// Any of them as observations (foreign files with `foreign`'s conventions); detections (everything but an
// observations file) resampled to common times (ResampleToCommonTimes with `sync`).
io::Observations LoadObservationsAnyFormat(const std::string& path, const bus::ChannelNames& names = {},
                                           const ForeignOptions& foreign = {}, const SyncSettings& sync = {});

}  // namespace rigrecon::interop
