// Test support: observations (docs/formats.md) -> the tag_frame_t events the capture daemons would publish, for
// driving the service in-process on rendered rigs (tests and benchmarks).
#pragma once

#include <vector>

#include "config/rig_config.h"
#include "io/observations.h"
#include "reconstruct/service.h"

namespace rigrecon::reconstruct::testing {

// A tag with all 4 corners ("<tag>:0".."<tag>:3"; its centre "<tag>:c" when present), arriving 5 ms after exposure,
// on the rig's TAGS_<camera> channel; in arrival order.
std::vector<Event> TagFrameEvents(const io::Observations& obs, const config::RigConfig& rig);

}  // namespace rigrecon::reconstruct::testing
