// Writes one encoded sample message of every type to DIR/<type>.bin and, next to it, DIR/<type>.expected:
// every field as the canonical "path=value" text (bus::DumpWire) that the Java and Python dumpers must
// reproduce from their own decoding of the .bin.
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "bus/safe_decode.h"
#include "bus/testing/sample_messages.h"

namespace {

template <class T>
bool Write(const std::string& dir, const std::string& name, const T& msg) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  if (msg.encode(buf.data(), 0, static_cast<int>(buf.size())) != static_cast<int>(buf.size())) return false;
  const std::string dump = rigrecon::bus::DumpWire(rigrecon::bus::layout::LayoutOf<T>(), T::getHash(), buf.data(), buf.size());
  if (dump.empty()) return false;
  std::ofstream(dir + "/" + name + ".bin", std::ios::binary).write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
  std::ofstream(dir + "/" + name + ".expected") << dump;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  using namespace rigrecon::bus::testing;
  const std::string dir = argv[1];
  bool ok = Write(dir, "tag_detection_t", MakeDetection(3, 10.5, 20.25)) && Write(dir, "tag_frame_t", MakeFrame()) &&
            Write(dir, "capture_status_t", MakeCaptureStatus()) && Write(dir, "affine_camera_t", MakeAffineCamera("c")) &&
            Write(dir, "planar_motion_t", MakePlanarMotion()) && Write(dir, "refplane_view_t", MakeView("v")) &&
            Write(dir, "refplane_t", MakeRefPlane()) && Write(dir, "reconstruct_status_t", MakeReconstructStatus());
  return ok ? 0 : 1;
}
