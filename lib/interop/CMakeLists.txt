# Detections and observations from other tools and formats (capture JSON lines, lcm-logs, apriltag_ros /
# TagSLAM files) and the tag roles of the batch solvers.
rigrecon_add_library(interop
  SOURCES detections.cc tag_roles.cc
  DEPS rigrecon::io rigrecon::bus rigrecon::config rigrecon::sync rigrecon::lcmtypes rigrecon::common LCM::lcm CLI11::CLI11
       nlohmann_json::nlohmann_json)
rigrecon_add_test(interop_detections_test SOURCES interop_test.cc DEPS rigrecon::interop)
