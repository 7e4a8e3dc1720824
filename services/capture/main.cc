// rigrecon-capture: one camera (V4L2 device, video file or image folder) -> AprilTag detections on LCM.
// Everything lives in lib/capture (capture/capture_cli.h); see --help.
#include "capture/capture_cli.h"

int main(int argc, char** argv) { return rigrecon::capture::RunCaptureMain(argc, argv); }
