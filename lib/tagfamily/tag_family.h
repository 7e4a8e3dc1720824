// libapriltag's tag families by name: one table for the capture daemon's detector and the renderer.
#pragma once

#include <string>
#include <vector>

struct apriltag_family;

namespace rigrecon::tagfamily {

// The families libapriltag 3.3 ships, alphabetically: tag16h5, tag25h9, tag36h10, tag36h11, tagCircle21h7,
// tagCircle49h12, tagCustom48h12, tagStandard41h12, tagStandard52h13.
std::vector<std::string> Names();
bool Known(const std::string& name);

// Owns one family (libapriltag's <name>_create / <name>_destroy).
class Family {
 public:
  // Throws InputError for an unknown name (the message lists the known ones).
  explicit Family(const std::string& name);
  ~Family();
  Family(const Family&) = delete;
  Family& operator=(const Family&) = delete;

  const std::string& name() const { return name_; }
  apriltag_family* get() const { return family_; }

 private:
  std::string name_;
  apriltag_family* family_ = nullptr;
  void (*destroy_)(apriltag_family*) = nullptr;
};

}  // namespace rigrecon::tagfamily
