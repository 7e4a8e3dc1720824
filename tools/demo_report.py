#!/usr/bin/env python3
"""Prints the demo's table from demo-out/ and checks it against the documented bounds (README, "The demo").

Inputs (written by tools/demo): eval_planar.json (rigrecon-eval planar --json), log_summary.json
(rigrecon-logstat), topview stats (rigrecon-plot output in plot.json), planar_result.json.
Writes summary.json. Exit status 0 = every bound met, 1 = a bound exceeded, 2 = missing input.
"""
import json
import math
import os
import re
import sys

# Bounds on the accuracy of the final rig estimate, per preset. Documented in README.md. The small preset
# (10 fps, 9 s: few windows) is a smoke test of the whole pipeline, hence looser bounds.
BOUNDS_BY_PRESET = {
    "default": {
        "camera_direction_error_deg_max": 3.0,   # worst camera viewing direction vs truth
        "angle_error_max_deg": 5.0,              # worst per-frame object rotation error after the gauge alignment
        "trajectory_rel": 0.05,                  # RMS trajectory error / RMS spread of the true trajectory
        "reprojection_rms_px": 3.0,              # planar solution's reprojection RMS
        "frames_dropped_frac": 0.02,             # TAGS frames lost on the bus (sequence gaps / expected)
        "clock_offset_error_us_max": 5000.0,     # live clock offset estimate vs the rendered offsets (untold);
                                                 # the affine model's bias on this perspective rig: 1-3 ms
    },
    "small": {
        "camera_direction_error_deg_max": 5.0,
        "angle_error_max_deg": 25.0,
        "trajectory_rel": 0.25,
        "reprojection_rms_px": 3.0,
        "frames_dropped_frac": 0.05,
        "clock_offset_error_us_max": 5000.0,
    },
}
BOUNDS = BOUNDS_BY_PRESET["default"]


def load(path):
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError) as e:
        print(f"demo: cannot read {path}: {e}", file=sys.stderr)
        return None


def find(d, *names, default=None):
    """First key of `names` found in dict d (recursively in sub-dicts)."""
    if not isinstance(d, dict):
        return default
    for n in names:
        if n in d:
            return d[n]
    for v in d.values():
        if isinstance(v, dict):
            r = find(v, *names, default=None)
            if r is not None:
                return r
    return default


def rig_reconstruct_settings(out):
    """window, step and frame period (s) from the rendered rig.yaml's reconstruct section."""
    vals = {"window": 60, "step": 10, "period_us": 33333}
    try:
        with open(os.path.join(out, "rig", "rig.yaml"), encoding="utf-8") as fh:
            text = fh.read()
    except OSError:
        return vals
    section = text.split("\nreconstruct:", 1)[-1]
    for key in vals:
        m = re.search(r"^\s+" + key + r":\s*([0-9]+)", section, re.M)
        if m:
            vals[key] = int(m.group(1))
    return vals


def kill_test_rows(out, logs):
    """--kill-test: a capture daemon SIGKILLed and restarted mid-run (tools/demo writes kill_test.json).

    Checked from the recorded results: windows keep being published while the camera is away (with the
    camera reported missing, status "degraded"), and after the restart the first window with the camera back
    comes within one window + one step of frames, plus 1 s for the daemon's start-up and the synchroniser.
    """
    kt = load(os.path.join(out, "kill_test.json")) if os.path.exists(os.path.join(out, "kill_test.json")) else None
    if not kt:
        return None
    cam, t_kill, t_up = kt["camera"], kt["killed_utime"], kt["restarted_utime"]
    rs = rig_reconstruct_settings(out)
    bound_s = (rs["window"] + rs["step"]) * rs["period_us"] / 1e6 + 1.0
    planar = logs.get("planar_timeline", [])
    status = logs.get("status_timeline", [])
    during = [p for p in planar if t_kill + 500_000 < p[0] < t_up]
    during_missing = [p for p in during if cam in p[2].split(",")]
    degraded = [s for s in status if t_kill < s[0] <= t_up + 1_000_000 and s[1] == "degraded"]
    back = [p for p in planar if p[0] > t_up and cam not in p[2].split(",")]
    recovery_s = (back[0][0] - t_up) / 1e6 if back else float("inf")
    rows = [
        (f"kill test: windows while {cam} was down (camera missing)", f"{len(during)} ({len(during_missing)})", None),
        ("kill test: 'degraded' status messages", f"{len(degraded)}", None),
        (f"kill test: restart -> first window with {cam}", f"{recovery_s:.2f} s", f"{bound_s:.2f}"),
    ]
    checks = {
        "kill_windows_during_outage_missing": 0 if during and len(during_missing) == len(during) else 1,
        "kill_degraded_reported": 0 if degraded else 1,
        "kill_recovery_s": recovery_s,
    }
    bounds = {"kill_windows_during_outage_missing": 0, "kill_degraded_reported": 0, "kill_recovery_s": bound_s}
    return {"rows": rows, "checks": checks, "bounds": bounds}


def clock_offset_rows(out, result):
    """True (rendered, rig/groundtruth.json) vs estimated (the service's live estimate in planar_result.json)
    clock offsets, each relative to the first camera; None when the service was told the offsets."""
    service_rig = os.path.join(out, "rig", "rig_service.yaml")
    truth = load(os.path.join(out, "rig", "groundtruth.json")) if os.path.exists(service_rig) else None
    if not truth:
        return None
    true = [(c["id"], c.get("clock_offset_us", 0)) for c in truth.get("cameras", [])]
    if not true or all(off == 0 for _, off in true):
        return None
    est = {c["id"]: c for c in result.get("cameras", []) if "clock_offset_us" in c}
    rows, worst = [], 0.0
    ref_id, ref_true = true[0]
    for cam, off in true:
        t = off - ref_true
        e = est.get(cam)
        if e is None:
            rows.append((f"clock offset {cam} - {ref_id}: true / estimated", f"{t / 1000:.2f} / none ms", None))
            worst = float("inf")
            continue
        err = e["clock_offset_us"] - t
        worst = max(worst, abs(err))
        rows.append((f"clock offset {cam} - {ref_id}: true / estimated +- std",
                     f"{t / 1000:.2f} / {e['clock_offset_us'] / 1000:.2f} +- {e.get('clock_offset_std_us', 0) / 1000:.2f} ms",
                     None))
    rows.append(("clock offset error (worst camera)", f"{worst:.0f} us", BOUNDS["clock_offset_error_us_max"]))
    return {"rows": rows, "checks": {"clock_offset_error_us_max": worst},
            "bounds": {"clock_offset_error_us_max": BOUNDS["clock_offset_error_us_max"]}}


def camera_pose_row(ev, cam_rel):
    """The cameras' error in the model the service solved in: pose (mm / deg) for perspective cameras, the
    relative error of the 2x4 matrices for affine ones."""
    if ev.get("model") == "perspective":
        orient = ev.get("camera_orientation_max_deg", float("nan"))
        if ev.get("units") == "m" and "camera_position_max_m" in ev:
            pos = f"{1000 * ev['camera_position_max_m']:.1f} mm"
        else:
            pos = f"{ev.get('camera_position_rel_max', float('nan')):.4f} rel"
        return ("worst camera position / orientation error", f"{pos} / {orient:.3f} deg", None)
    return ("camera matrix error (relative)", f"{cam_rel:.4f}", None)


def main():
    out, preset = sys.argv[1], (sys.argv[2] if len(sys.argv) > 2 else "default")
    global BOUNDS
    BOUNDS = BOUNDS_BY_PRESET.get(preset, BOUNDS_BY_PRESET["default"])
    ev = load(os.path.join(out, "eval_planar.json")) or {}
    logs = load(os.path.join(out, "log_summary.json")) or {}
    plot = load(os.path.join(out, "plot.json")) or {}
    result = load(os.path.join(out, "planar_result.json"))
    if result is None:
        return 2
    rows = []
    cam_err = plot.get("camera_direction_error_deg", {})
    for cam, err in sorted(cam_err.items()):
        rows.append((f"camera {cam} direction error", f"{err:.3f} deg", None))
    worst_cam = max(cam_err.values()) if cam_err else float("nan")
    ang = find(ev, "angle_max_rad")
    ang_deg = math.degrees(ang) if isinstance(ang, (int, float)) else float("nan")
    t_rel = find(ev, "t_rel", default=float("nan"))
    pts_rel = find(ev, "points_rel", default=float("nan"))
    cam_rel = find(ev, "camera_rel", default=float("nan"))
    rms = result.get("rms_px", float("nan"))
    rs = logs.get("reconstruct_status", {})
    lat50, lat99 = rs.get("latency_ms_p50", float("nan")), rs.get("latency_ms_p99", float("nan"))
    frames = sum(c.get("frames", 0) for c in logs.get("cameras", {}).values())
    gaps = sum(c.get("seq_gaps", 0) for c in logs.get("cameras", {}).values())
    cap_dropped = sum(c.get("dropped", 0) for c in logs.get("capture_status", {}).values())
    # seq gaps count every lost slot; the daemons' own drops (a daemon that fell behind the recording drops the
    # frames it is late for, like a camera driver) are in their final status: the rest was lost on the bus.
    lost_on_bus = max(0, gaps - cap_dropped)
    drop_frac = lost_on_bus / max(1, frames + gaps)
    rows += [
        ("worst camera direction error", f"{worst_cam:.3f} deg", BOUNDS["camera_direction_error_deg_max"]),
        ("object rotation error (max over frames)", f"{ang_deg:.3f} deg", BOUNDS["angle_error_max_deg"]),
        ("trajectory error (RMS / spread)", f"{t_rel:.4f}", BOUNDS["trajectory_rel"]),
        ("object points error (RMS / spread)", f"{pts_rel:.4f}", None),
        camera_pose_row(ev, cam_rel),
        ("reprojection RMS", f"{rms:.3f} px", BOUNDS["reprojection_rms_px"]),
        ("trajectory frames", f"{len(result.get('frames', []))}", None),
        ("latency exposure -> publish p50 / p99", f"{lat50:.1f} / {lat99:.1f} ms", None),
        ("tag frames received / lost on the bus", f"{frames} / {lost_on_bus}", None),
        ("frames dropped by the daemons", f"{cap_dropped}", None),
        ("planar windows OK / published", f"{logs.get('planar_ok', 0)} / {logs.get('planar_messages', 0)}", None),
        ("messages rejected by the service", f"{sum(rs.get('rejected', {}).values()) if rs else 'n/a'}", None),
    ]
    checks = {
        "camera_direction_error_deg_max": worst_cam,
        "angle_error_max_deg": ang_deg,
        "trajectory_rel": t_rel,
        "reprojection_rms_px": rms,
        "frames_dropped_frac": drop_frac,
    }
    bounds = {k: v for k, v in BOUNDS.items() if k in checks}
    clocks = clock_offset_rows(out, result)
    if clocks:
        rows += clocks["rows"]
        checks.update(clocks["checks"])
        bounds.update(clocks["bounds"])
    kill = kill_test_rows(out, logs)
    if kill:
        rows += kill["rows"]
        checks.update(kill["checks"])
        bounds.update(kill["bounds"])
    failed = [k for k, v in checks.items() if not (isinstance(v, (int, float)) and v <= bounds[k])]
    width = max(len(r[0]) for r in rows)
    print(f"\nrigrecon demo ({preset}): planar status {result.get('status')}")
    print("-" * (width + 32))
    for name, value, bound in rows:
        b = f"(bound {bound})" if bound is not None else ""
        print(f"{name:<{width}}  {value:>18}  {b}")
    print("-" * (width + 32))
    summary = {"format": "rigrecon.demo_summary/1", "preset": preset, "planar_status": result.get("status"),
               "values": checks, "bounds": bounds, "failed": failed,
               "latency_ms": {"p50": lat50, "p99": lat99}}
    with open(os.path.join(out, "summary.json"), "w", encoding="utf-8") as fh:
        json.dump(summary, fh, indent=2)
    if failed:
        print("demo: bounds exceeded: " + ", ".join(failed))
        return 1
    print(f"demo: all bounds met. Files in {out}: planar_result.json, groundtruth.json, "
          "demo.lcm, topview.png, points.ply, eval_planar.json, log_summary.json, summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
