// Test support: an observations file (rigrecon.observations/1, e.g. rigrecon-synth's) as the tag_frame_t stream
// the capture daemons would publish for it, ready for ReplayEvents (service.h).
#pragma once

#include <vector>

#include "config/rig_config.h"
#include "io/observations.h"
#include "reconstruct/service.h"

namespace rigrecon::reconstruct::testing {

// One tag_frame_t per observation frame on the rig's TAGS_<camera> channel, arriving 5 ms after exposure; a tag
// is published when all 4 corners are present (its centre "c" when given, else the corners' mean). Sorted by
// arrival.
std::vector<Event> TagFrameEvents(const io::Observations& obs, const config::RigConfig& rig);

}  // namespace rigrecon::reconstruct::testing
