#include "interop/detections.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "bus/router.h"
#include "bus/tag_frame_validator.h"
#include "common/check.h"
#include "io/json_util.h"
#include "sync/frame_synchronizer.h"

namespace rigrecon::interop {
namespace {

using Json = nlohmann::json;

double Number(const Json& j, const std::string& what) {
  if (!j.is_number()) throw InputError(what + " is not a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(what + " is not finite");
  return v;
}

void Point(const Json& j, double out[2], double offset, const std::string& what) {
  if (!j.is_array() || j.size() != 2) throw InputError(what + " is not [x, y]");
  out[0] = Number(j[0], what) + offset;
  out[1] = Number(j[1], what) + offset;
}

// Centre of a tag from its corners when a file has none: the intersection of the diagonals (the homography
// image of the tag's origin, as libapriltag's own centre).
void CentreFromCorners(tag_detection_t* d) {
  const double* a = d->corners[0];
  const double* b = d->corners[1];
  const double* c = d->corners[2];
  const double* e = d->corners[3];
  // Lines a-c and b-e: a + s (c - a) = b + u (e - b).
  const double r[2] = {c[0] - a[0], c[1] - a[1]}, q[2] = {e[0] - b[0], e[1] - b[1]};
  const double den = r[0] * q[1] - r[1] * q[0];
  if (std::abs(den) < 1e-12) {
    d->center[0] = (a[0] + b[0] + c[0] + e[0]) / 4;
    d->center[1] = (a[1] + b[1] + c[1] + e[1]) / 4;
    return;
  }
  const double s = ((b[0] - a[0]) * q[1] - (b[1] - a[1]) * q[0]) / den;
  d->center[0] = a[0] + s * r[0];
  d->center[1] = a[1] + s * r[1];
}

tag_detection_t Detection(const Json& dj, double offset, const std::string& what) {
  if (!dj.is_object()) throw InputError(what + " is not an object");
  tag_detection_t d{};
  const Json* id = dj.contains("id") ? &dj["id"] : dj.contains("tag_id") ? &dj["tag_id"] : nullptr;
  if (id && id->is_array() && id->size() == 1) id = &(*id)[0];  // apriltag_ros: "id": [n] (bundles: several)
  if (!id || !id->is_number_integer() || id->get<int64_t>() < 0) throw InputError(what + ": missing tag id");
  d.id = id->get<int>();
  if (dj.contains("hamming") && dj["hamming"].is_number_integer()) d.hamming = dj["hamming"].get<int>();
  for (const char* m : {"margin", "decision_margin"}) {
    if (dj.contains(m) && dj[m].is_number()) d.decision_margin = dj[m].get<float>();
  }
  if (!dj.contains("corners") || !dj["corners"].is_array() || dj["corners"].size() != 4) {
    throw InputError(what + ": \"corners\" must hold 4 points");
  }
  for (int k = 0; k < 4; ++k) Point(dj["corners"][static_cast<std::size_t>(k)], d.corners[k], offset, what + " corner");
  const char* centre = dj.contains("center") ? "center" : dj.contains("centre") ? "centre" : nullptr;
  if (centre) Point(dj[centre], d.center, offset, what + " center");
  else CentreFromCorners(&d);
  return d;
}

int64_t TimeUs(const Json& t, double scale_us, const std::string& what) {
  double seconds_or_units = 0;
  if (t.is_object()) {  // ROS time: {"sec"/"secs", "nanosec"/"nsecs"}
    const char* s = t.contains("sec") ? "sec" : "secs";
    const char* n = t.contains("nanosec") ? "nanosec" : "nsecs";
    if (!t.contains(s)) throw InputError(what + ": time object without sec/secs");
    const double ns = t.contains(n) ? Number(t[n], what) : 0;
    return static_cast<int64_t>(std::llround(Number(t[s], what) * 1e6 + ns * 1e-3));
  }
  seconds_or_units = Number(t, what);
  const double scale = scale_us > 0 ? scale_us : (t.is_number_float() ? 1e6 : 1.0);
  return static_cast<int64_t>(std::llround(seconds_or_units * scale));
}

void Finish(tag_frame_t* f) {
  f->num_detections = static_cast<int32_t>(f->detections.size());
  for (auto& d : f->detections) {
    d.utime = f->utime;
    d.seq = f->seq;
  }
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false;
  for (char ch : line) {
    if (ch == '"') quoted = !quoted;
    else if ((ch == ',' || ch == ';' || ch == '\t') && !quoted) out.push_back(cell), cell.clear();
    else if (ch != '\r') cell += ch;
  }
  out.push_back(cell);
  for (auto& c : out) {
    const auto b = c.find_first_not_of(' '), e = c.find_last_not_of(' ');
    c = b == std::string::npos ? "" : c.substr(b, e - b + 1);
  }
  return out;
}

// Groups sightings into frames by (camera, time), in order of first appearance.
class FrameCollector {
 public:
  void Add(const std::string& camera, int64_t utime, tag_detection_t d, const ForeignOptions& o) {
    const auto key = std::make_pair(camera, utime);
    auto it = index_.find(key);
    if (it == index_.end()) {
      tag_frame_t f{};
      f.utime = utime;
      f.seq = seq_[camera]++;
      f.camera_id = camera;
      f.width = o.width;
      f.height = o.height;
      f.source = "import";
      it = index_.emplace(key, frames_.size()).first;
      frames_.push_back(std::move(f));
    }
    frames_[it->second].detections.push_back(d);
  }
  std::vector<tag_frame_t> Take() {
    for (auto& f : frames_) Finish(&f);
    return std::move(frames_);
  }

 private:
  std::map<std::pair<std::string, int64_t>, std::size_t> index_;
  std::map<std::string, int64_t> seq_;
  std::vector<tag_frame_t> frames_;
};

std::vector<tag_frame_t> ParseForeignCsv(const std::string& text, const std::string& what, const ForeignOptions& o) {
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> header;
  std::size_t line_no = 0;
  while (header.empty() && std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    header = SplitCsv(line);
  }
  auto column = [&](std::initializer_list<const char*> names) -> int {
    for (const char* n : names) {
      for (std::size_t i = 0; i < header.size(); ++i) {
        if (strcasecmp(header[i].c_str(), n) == 0) return static_cast<int>(i);
      }
    }
    return -1;
  };
  const int ct = column({"time", "stamp", "utime", "t", "timestamp"});
  const int cc = column({"camera", "camera_id", "frame_id", "cam"});
  const int ci = column({"tag_id", "id"});
  int corner[8];
  const char* names[8][2] = {{"x0", "c0x"}, {"y0", "c0y"}, {"x1", "c1x"}, {"y1", "c1y"},
                             {"x2", "c2x"}, {"y2", "c2y"}, {"x3", "c3x"}, {"y3", "c3y"}};
  for (int k = 0; k < 8; ++k) corner[k] = column({names[k][0], names[k][1]});
  const int cx = column({"cx", "center_x"}), cy = column({"cy", "center_y"});
  if (ct < 0 || cc < 0 || ci < 0) throw InputError(what + ": the CSV header needs time, camera and tag_id columns");
  for (int k = 0; k < 8; ++k) {
    if (corner[k] < 0) throw InputError(what + ": the CSV header needs x0,y0,...,x3,y3 corner columns");
  }
  const bool utime_column = strcasecmp(header[static_cast<std::size_t>(ct)].c_str(), "utime") == 0;
  FrameCollector frames;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const std::string lw = what + " line " + std::to_string(line_no);
    const auto cells = SplitCsv(line);
    auto cell = [&](int i) -> const std::string& {
      if (i >= static_cast<int>(cells.size())) throw InputError(lw + ": too few columns");
      return cells[static_cast<std::size_t>(i)];
    };
    auto number = [&](int i) {
      try {
        std::size_t used = 0;
        const double v = std::stod(cell(i), &used);
        if (used != cell(i).size() || !std::isfinite(v)) throw std::invalid_argument("");
        return v;
      } catch (const std::logic_error&) {
        throw InputError(lw + ": '" + cell(i) + "' is not a number");
      }
    };
    tag_detection_t d{};
    const double id = number(ci);
    if (id < 0 || id != std::floor(id)) throw InputError(lw + ": bad tag id");
    d.id = static_cast<int32_t>(id);
    for (int k = 0; k < 4; ++k) {
      d.corners[k][0] = number(corner[2 * k]) + o.pixel_offset;
      d.corners[k][1] = number(corner[2 * k + 1]) + o.pixel_offset;
    }
    if (cx >= 0 && cy >= 0) {
      d.center[0] = number(cx) + o.pixel_offset;
      d.center[1] = number(cy) + o.pixel_offset;
    } else {
      CentreFromCorners(&d);
    }
    const std::string& ts = cell(ct);
    const double t = number(ct);
    const bool is_float = ts.find_first_of(".eE") != std::string::npos;
    const double scale = o.time_scale_us > 0 ? o.time_scale_us : (utime_column || !is_float ? 1.0 : 1e6);
    if (cell(cc).empty()) throw InputError(lw + ": empty camera");
    frames.Add(cell(cc), static_cast<int64_t>(std::llround(t * scale)), d, o);
  }
  return frames.Take();
}

std::vector<tag_frame_t> ParseForeignJson(const std::string& text, const std::string& what, const ForeignOptions& o) {
  const Json root = io::ParseJson(text, what);
  const Json* list = &root;
  if (root.is_object() && root.contains("detections")) list = &root["detections"];
  if (!list->is_array()) throw InputError(what + ": expected an array of detections or {\"detections\": [...]}");
  FrameCollector frames;
  std::size_t index = 0;
  for (const Json& e : *list) {
    const std::string ew = what + ": element " + std::to_string(index++);
    if (!e.is_object()) throw InputError(ew + " is not an object");
    const Json* header = e.contains("header") && e["header"].is_object() ? &e["header"] : &e;
    const char* tk = header->contains("stamp") ? "stamp" : header->contains("time") ? "time" : "utime";
    if (!header->contains(tk)) throw InputError(ew + ": no time (time, stamp or header.stamp)");
    const bool is_utime = std::strcmp(tk, "utime") == 0;
    const int64_t utime = TimeUs((*header)[tk], is_utime ? 1.0 : o.time_scale_us, ew + " time");
    std::string camera;
    for (const Json* h : {&e, header}) {
      for (const char* ck : {"camera", "camera_id", "frame_id"}) {
        if (camera.empty() && h->contains(ck) && (*h)[ck].is_string()) camera = (*h)[ck].get<std::string>();
      }
    }
    if (camera.empty()) throw InputError(ew + ": no camera (camera, camera_id or frame_id)");
    if (e.contains("detections")) {
      if (!e["detections"].is_array()) throw InputError(ew + ": \"detections\" is not an array");
      std::size_t k = 0;
      for (const Json& dj : e["detections"]) {
        frames.Add(camera, utime, Detection(dj, o.pixel_offset, ew + " detection " + std::to_string(k++)), o);
      }
    } else {
      frames.Add(camera, utime, Detection(e, o.pixel_offset, ew), o);
    }
  }
  return frames.Take();
}

}  // namespace

std::vector<tag_frame_t> ParseCaptureJsonLines(const std::string& text, const std::string& what) {
  std::vector<tag_frame_t> frames;
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string lw = what + " line " + std::to_string(line_no);
    Json j;
    try {
      j = Json::parse(line);
    } catch (const Json::exception& e) {
      throw InputError(lw + ": not JSON (" + std::string(e.what()).substr(0, 80) + ")");
    }
    if (!j.is_object() || !j.contains("camera") || !j["camera"].is_string() || !j.contains("utime") ||
        !j["utime"].is_number_integer() || !j.contains("detections") || !j["detections"].is_array()) {
      throw InputError(lw + ": not a capture line (camera, utime, detections)");
    }
    tag_frame_t f{};
    f.camera_id = j["camera"].get<std::string>();
    f.utime = j["utime"].get<int64_t>();
    f.seq = j.contains("seq") && j["seq"].is_number_integer() ? j["seq"].get<int64_t>() : 0;
    f.source = j.contains("source") && j["source"].is_string() ? j["source"].get<std::string>() : "";
    for (const char* k : {"width", "height"}) {
      if (j.contains(k) && j[k].is_number_integer()) (std::strcmp(k, "width") == 0 ? f.width : f.height) = j[k].get<int>();
    }
    std::size_t k = 0;
    for (const Json& dj : j["detections"]) f.detections.push_back(Detection(dj, 0.0, lw + " detection " + std::to_string(k++)));
    Finish(&f);
    frames.push_back(std::move(f));
  }
  return frames;
}

std::vector<tag_frame_t> ReadLcmLogTagFrames(const std::string& path, const bus::ChannelNames& names,
                                             LogReadSummary* summary) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw InputError("cannot read the lcm-log " + path);
  std::vector<tag_frame_t> frames;
  LogReadSummary s;
  int64_t now = 0;
  bus::MessageRouter router;
  bus::TagFrameLimits limits;                 // any camera; the log's own event times are "now"
  limits.backwards_tolerance_us = INT64_MAX / 4;  // a batch input may hold several runs: keep them all
  bus::TagFrameValidator validator(limits, names, [&now] { return now; });
  router.Add<tag_frame_t>(
      names.TagsPattern(), [&frames](const tag_frame_t& f, const bus::ReceiveInfo&) { frames.push_back(f); },
      validator.AsValidator());
  const std::regex tags(names.TagsPattern());
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    ++s.events;
    now = e->timestamp;
    if (!std::regex_match(e->channel, tags)) continue;
    const bus::ReceiveInfo info{e->channel, e->timestamp, static_cast<std::size_t>(e->datalen)};
    if (router.Dispatch(e->data, static_cast<std::size_t>(e->datalen), info)) ++s.accepted;
    else ++s.rejected;
  }
  if (summary) *summary = s;
  return frames;
}

std::vector<tag_frame_t> ParseForeignDetections(const std::string& text, const std::string& what,
                                                const ForeignOptions& options) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw InputError(what + " is empty");
  if (text[first] == '[' || text[first] == '{') return ParseForeignJson(text, what, options);
  return ParseForeignCsv(text, what, options);
}

io::Observations TagFramesToObservations(const std::vector<tag_frame_t>& frames) {
  io::Observations obs;
  std::map<std::string, std::size_t> camera_index;
  for (const tag_frame_t& f : frames) {
    auto it = camera_index.find(f.camera_id);
    if (it == camera_index.end()) {
      it = camera_index.emplace(f.camera_id, obs.cameras.size()).first;
      obs.cameras.push_back({f.camera_id, 0, 0, std::nullopt, {}});
    }
    io::CameraInfo& cam = obs.cameras[it->second];
    if (f.width > 0 && f.height > 0) cam.width = f.width, cam.height = f.height;
    io::ObservationFrame of;
    of.utime = f.utime;
    of.camera = f.camera_id;
    for (const tag_detection_t& d : f.detections) {
      const std::string tag = std::to_string(d.id);
      for (int k = 0; k < 4; ++k) of.points[tag + ":" + std::to_string(k)] = {d.corners[k][0], d.corners[k][1]};
      of.points[tag + ":c"] = {d.center[0], d.center[1]};
    }
    obs.frames.push_back(std::move(of));
  }
  return obs;
}

std::string DetectInputFormat(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path + ": " + std::strerror(errno));
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const auto* u = reinterpret_cast<const unsigned char*>(head.data());
  if (head.size() >= 4 && u[0] == 0xED && u[1] == 0xA1 && u[2] == 0xDA && u[3] == 0x01) return "lcm";  // event magic
  const auto first = head.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw InputError(path + " is empty");
  if (head[first] == '[') return "json";
  if (head[first] != '{') return "csv";
  if (head.find("\"rigrecon.observations/") != std::string::npos) return "observations";
  const auto eol = head.find('\n', first);
  const Json line = Json::parse(head.substr(first, eol == std::string::npos ? std::string::npos : eol - first), nullptr, false);
  if (!line.is_discarded() && line.is_object() && line.contains("camera") && line.contains("detections") &&
      line.contains("utime")) {
    return "capture";
  }
  return head.find("\"format\"") != std::string::npos ? "observations" : "json";
}

io::Observations ResampleToCommonTimes(const io::Observations& obs, const SyncSettings& settings) {
  if (!settings.resample || obs.cameras.size() < 2 || obs.frames.empty()) return obs;
  std::map<int64_t, std::set<std::string>> cameras_at;
  std::map<std::string, std::vector<int64_t>> times;
  for (const auto& f : obs.frames) {
    cameras_at[f.utime].insert(f.camera);
    times[f.camera].push_back(f.utime);
  }
  const bool synchronous = std::all_of(cameras_at.begin(), cameras_at.end(),
                                       [&](const auto& e) { return e.second.size() == obs.cameras.size(); });
  if (synchronous) return obs;
  sync::SyncOptions so;
  for (const auto& c : obs.cameras) so.cameras.push_back(c.id);
  so.clock_offset_us = settings.clock_offset_us;
  so.period_us = settings.period_us;
  if (so.period_us <= 0) {
    std::vector<int64_t> d;
    for (auto& [cam, t] : times) {
      std::sort(t.begin(), t.end());
      for (std::size_t i = 1; i < t.size(); ++i) {
        if (t[i] > t[i - 1]) d.push_back(t[i] - t[i - 1]);
      }
    }
    if (d.empty()) return obs;
    std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
    so.period_us = d[d.size() / 2];
  }
  so.tolerance_us = settings.tolerance_us > 0 ? settings.tolerance_us : so.period_us * 6 / 5;
  so.max_buffer_frames = 100000;  // batch: the synchroniser's bound (about 55 min of one camera at 30 fps)
  sync::FrameSynchronizer synchronizer(so);
  std::vector<const io::ObservationFrame*> order;
  for (const auto& f : obs.frames) order.push_back(&f);
  std::stable_sort(order.begin(), order.end(), [](const auto* a, const auto* b) { return a->utime < b->utime; });
  std::map<std::string, int64_t> seq;
  std::vector<sync::SyncedFrame> synced;
  for (const auto* f : order) {
    synchronizer.Add(f->camera, f->utime, seq[f->camera]++, f->points);
    for (auto& s : synchronizer.Poll()) synced.push_back(std::move(s));
  }
  for (auto& s : synchronizer.Flush()) synced.push_back(std::move(s));
  io::Observations out;
  out.cameras = obs.cameras;
  out.tags = obs.tags;
  for (const auto& s : synced) {
    for (std::size_t k = 0; k < s.points.size(); ++k) {
      if (!s.points[k].empty()) out.frames.push_back({s.utime, obs.cameras[k].id, s.points[k]});
    }
  }
  return out;
}

io::Observations LoadObservationsAnyFormat(const std::string& path, const bus::ChannelNames& names,
                                           const ForeignOptions& foreign, const SyncSettings& sync) {
  const std::string format = DetectInputFormat(path);
  if (format == "lcm") {
    LogReadSummary s;
    auto frames = ReadLcmLogTagFrames(path, names, &s);
    if (frames.empty()) {
      throw InputError(path + ": no valid tag frames on " + names.TagsPattern() + " (" + std::to_string(s.events) +
                       " events, " + std::to_string(s.rejected) + " rejected)");
    }
    return ResampleToCommonTimes(TagFramesToObservations(frames), sync);
  }
  const std::string text = io::ReadTextFile(path);
  if (format == "capture") return ResampleToCommonTimes(TagFramesToObservations(ParseCaptureJsonLines(text, path)), sync);
  if (format == "observations") return io::ParseObservations(text, path);
  return ResampleToCommonTimes(TagFramesToObservations(ParseForeignDetections(text, path, foreign)), sync);
}

}  // namespace rigrecon::interop

namespace rigrecon::interop {

io::Observations ImportDetectionsFile(const std::string& path, const ImportOptions& options) {
  ForeignOptions fo = options.foreign;
  if (options.pixel_origin == "opencv") fo.pixel_offset = 0.5;
  else if (options.pixel_origin == "apriltag") fo.pixel_offset = 0.0;
  else throw InputError("--pixel-origin must be apriltag or opencv, not '" + options.pixel_origin + "'");
  const std::string& f = options.format;
  io::Observations obs;
  if (f == "auto") {
    obs = LoadObservationsAnyFormat(path, options.names, fo, options.sync);
  } else if (f == "lcm" || f == "observations" || f == "capture" || f == "csv" || f == "json") {
    const std::string found = DetectInputFormat(path);
    if (found != f && !((f == "csv" || f == "json") && (found == "csv" || found == "json"))) {
      throw InputError(path + " looks like " + found + ", not " + f);
    }
    obs = LoadObservationsAnyFormat(path, options.names, fo, options.sync);
  } else {
    throw InputError("--format must be auto, csv, json, capture, lcm or observations, not '" + f + "'");
  }
  if (options.tags) obs.tags = options.tags;
  if (fo.width > 0 && fo.height > 0) {
    for (auto& c : obs.cameras) {
      if (c.width == 0) c.width = fo.width, c.height = fo.height;
    }
  }
  return obs;
}

}  // namespace rigrecon::interop
