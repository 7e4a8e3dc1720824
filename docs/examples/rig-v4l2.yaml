# A real rig: four USB (UVC) cameras on one host, 1280x720 MJPG at 30 fps, a box with tag36h11 tags 0-5 moving on
# a table, static tags 10-13 and the reference tag 20 on the table top. docs/deploy.md explains every choice.
# Device names: /dev/v4l/by-id/ names stay the same across reboots and USB ports (/dev/videoN do not); list them
# with `ls -l /dev/v4l/by-id/` and keep the ones ending in -video-index0 (index1 is the metadata node).
rig: lab-table
lcm:
  url: "udpm://239.255.76.67:7667?ttl=0"   # one host; several hosts on one LAN: ttl=1 (docs/deploy.md)
  channel_prefix: ""
  channel_suffix: ""
tags:
  family: tag36h11
  object_ids: [0, 1, 2, 3, 4, 5]
  world_ids: [10, 11, 12, 13]
  reference_id: 20
detector:
  quad_decimate: 2.0            # 1280x720 -> detection on 640x360: ~4 ms per frame on one core
  quad_sigma: 0.0
  nthreads: 1
  refine_edges: true
  decode_sharpening: 0.25
  max_hamming: 1                # a real scene has more clutter than a render: accept at most 1 corrected bit
  min_decision_margin: 30.0
cameras:
  - id: cam0
    backend: v4l2
    source: /dev/v4l/by-id/usb-046d_HD_Pro_Webcam_C920_A1B2C3D4-video-index0
    width: 1280
    height: 720
    fps: 30
    pixel_format: MJPG          # 1280x720 YUYV at 30 fps does not fit USB 2.0; MJPG does
    intrinsics: cam0.yaml       # OpenCV calibration YAML (relative to this file), e.g. from a Kalibr/ROS export
    clock_offset_us: 0
  - id: cam1
    backend: v4l2
    source: /dev/v4l/by-id/usb-046d_HD_Pro_Webcam_C920_E5F6A7B8-video-index0
    width: 1280
    height: 720
    fps: 30
    pixel_format: MJPG
    intrinsics: cam1.yaml
    clock_offset_us: 0
  - id: cam2
    backend: v4l2
    source: /dev/v4l/by-id/usb-046d_HD_Pro_Webcam_C920_C9D0E1F2-video-index0
    width: 1280
    height: 720
    fps: 30
    pixel_format: MJPG
    intrinsics: cam2.yaml
    clock_offset_us: 0
  - id: cam3
    backend: v4l2
    source: /dev/v4l/by-id/usb-046d_HD_Pro_Webcam_C920_A3B4C5D6-video-index0
    width: 1280
    height: 720
    fps: 30
    pixel_format: MJPG
    intrinsics: cam3.yaml
    clock_offset_us: 0
reconstruct:
  window: 60                    # 2 s of synchronised frames per window
  step: 10                      # a new window every 1/3 s
  period_us: 33333
  sync_tolerance_us: 40000
  keyframe_history: 600
  refine: true
