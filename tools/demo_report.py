#!/usr/bin/env python3
"""Prints the demo's table from demo-out/ and checks it against the documented bounds (README, "The demo").

Inputs (written by tools/demo): eval_planar.json (rigrecon-eval planar --json), log_summary.json
(rigrecon-logstat, with the last REFPLANE solve), topview stats (rigrecon-plot output in plot.json),
planar_result.json, rig/groundtruth.json (the reference-plane rows).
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
# The table rig (calibrated perspective cameras 1.2-2.5 m away, metric): the cameras' poses in mm / deg, the
# trajectory in mm, the reprojection RMS against the detection-noise floor the run itself measures (detected
# corners in demo.lcm against the renderer's exact ones; docs/formats.md rms_px), and the live clock offsets 1 ms.
BOUNDS_BY_PRESET["table"] = dict(BOUNDS_BY_PRESET["default"], **{
    "clock_offset_error_us_max": 1000.0,
    "camera_orientation_max_deg": 0.3,
    "camera_position_max_mm": 10.0,
    "trajectory_rms_mm": 3.0,
    "reprojection_over_floor": 1.2,           # reprojection RMS / detection-noise floor
})
BOUNDS_BY_PRESET["far"] = BOUNDS_BY_PRESET["default"]  # the 20 m rig under its demo name
BOUNDS = BOUNDS_BY_PRESET["default"]
# The reference-plane solve's world-tag corners in a metric frame (calibrated rigs, docs/math.md §B.14); only
# checked when the service published a metric solve.
REFPLANE_CORNER_RMS_MM_MAX = 10.0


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


def detection_noise_floor(out):
    """RMS 2-D error of the detected object points (detections.json: demo.lcm's tag frames at their own times,
    rigrecon-import --raw-times) against the renderer's exact ones (rig/observations.json, same camera, same
    exposure: the log's utime minus the demo's clock shift). The floor a reprojection RMS is judged against.
    Returns (rms_px, number of points) or None."""
    det = load(os.path.join(out, "detections.json"))
    exact = load(os.path.join(out, "rig", "observations.json"))
    try:
        shift = int(open(os.path.join(out, "clock_shift_us"), encoding="utf-8").read())
    except (OSError, ValueError):
        return None
    if not det or not exact:
        return None
    object_ids = set((exact.get("tags") or {}).get("object_ids", []))
    truth = {(f["camera"], f["utime"]): f["points"] for f in exact.get("frames", [])}
    se, n = 0.0, 0
    for f in det.get("frames", []):
        pts = truth.get((f["camera"], f["utime"] - shift))
        if pts is None:
            continue
        for pid, uv in f["points"].items():
            x = pts.get(pid)
            if x is None or (object_ids and int(pid.split(":")[0]) not in object_ids):
                continue
            se += (uv[0] - x[0]) ** 2 + (uv[1] - x[1]) ** 2
            n += 1
    return (math.sqrt(se / n), n) if n else None


def metric_rows(ev, result, floor):
    """The table rig's metric rows (perspective result in metres): worst camera orientation and position, the
    trajectory RMS in mm, the reprojection RMS over the detection-noise floor."""
    rows, checks = [], {}
    if ev.get("model") != "perspective" or ev.get("units") != "m":
        checks.update({"camera_orientation_max_deg": float("nan"), "camera_position_max_mm": float("nan"),
                       "trajectory_rms_mm": float("nan")})
        rows.append(("metric pose rows", "not a metric perspective result", None))
    else:
        checks["camera_orientation_max_deg"] = ev.get("camera_orientation_max_deg", float("nan"))
        checks["camera_position_max_mm"] = 1000 * ev.get("camera_position_max_m", float("nan"))
        checks["trajectory_rms_mm"] = 1000 * ev.get("t_rms", float("nan"))
        rows += [
            ("worst camera orientation error", f"{checks['camera_orientation_max_deg']:.3f} deg",
             BOUNDS["camera_orientation_max_deg"]),
            ("worst camera position error", f"{checks['camera_position_max_mm']:.2f} mm", BOUNDS["camera_position_max_mm"]),
            ("trajectory RMS error", f"{checks['trajectory_rms_mm']:.2f} mm", BOUNDS["trajectory_rms_mm"]),
        ]
    rms = result.get("rms_px", float("nan"))
    if floor is None:
        rows.append(("detection noise floor (detected vs exact corners)", "not measured", None))
        checks["reprojection_over_floor"] = float("nan")
    else:
        rows.append(("detection noise floor (detected vs exact corners, RMS)", f"{floor[0]:.3f} px ({floor[1]} points)",
                     None))
        checks["reprojection_over_floor"] = rms / floor[0] if floor[0] > 0 else float("nan")
        rows.append(("reprojection RMS / detection noise floor", f"{checks['reprojection_over_floor']:.3f}",
                     BOUNDS["reprojection_over_floor"]))
    return {"rows": rows, "checks": checks, "bounds": {k: BOUNDS[k] for k in checks}}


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


# ---- the reference-plane solve (docs/math.md §B.14): 3x3 / 4x4 helpers (no numpy on a bare Debian) ----------
def _mat(T, n=4):
    """Row-major list of n*n numbers or list of rows -> list of rows."""
    if T and not isinstance(T[0], list):
        return [list(T[i * n:(i + 1) * n]) for i in range(n)]
    return [list(r) for r in T]


def _rot(T):
    return [row[:3] for row in T[:3]]


def _mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]


def _tr(A):
    return [list(r) for r in zip(*A)]


def _mv(A, v):
    return [sum(A[i][k] * v[k] for k in range(len(v))) for i in range(len(A))]


def _sub(a, b):
    return [x - y for x, y in zip(a, b)]


def _norm(a):
    return math.sqrt(sum(x * x for x in a))


def _angle_deg(R):
    c = (R[0][0] + R[1][1] + R[2][2] - 1) / 2
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _centre(T):
    """Camera centre -R^T t of T_camera_frame."""
    return [-x for x in _mv(_tr(_rot(T)), [T[0][3], T[1][3], T[2][3]])]


def _quat(R):
    w = math.sqrt(max(0.0, 1 + R[0][0] + R[1][1] + R[2][2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0][0] - R[1][1] - R[2][2])) / 2, R[2][1] - R[1][2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0][0] + R[1][1] - R[2][2])) / 2, R[0][2] - R[2][0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0][0] - R[1][1] + R[2][2])) / 2, R[1][0] - R[0][1])
    return [w, x, y, z]


def _from_quat(q):
    n = _norm(q)
    w, x, y, z = (c / n for c in q)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def _rigid_fit(src, dst):
    """Horn's closed form: R, t minimising sum |R src_i + t - dst_i|^2 (the largest eigenvector of his 4x4 N by
    power iteration on N + |N| I, positive definite)."""
    n = len(src)
    ms = [sum(p[i] for p in src) / n for i in range(3)]
    md = [sum(p[i] for p in dst) / n for i in range(3)]
    S = [[sum((a[i] - ms[i]) * (b[j] - md[j]) for a, b in zip(src, dst)) for j in range(3)] for i in range(3)]
    (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = S
    N = [[xx + yy + zz, yz - zy, zx - xz, xy - yx],
         [yz - zy, xx - yy - zz, xy + yx, zx + xz],
         [zx - xz, xy + yx, -xx + yy - zz, yz + zy],
         [xy - yx, zx + xz, yz + zy, -xx - yy + zz]]
    shift = sum(abs(v) for row in N for v in row) + 1e-300
    q = [1.0, 0.0, 0.0, 0.0]
    for _ in range(500):
        q = [sum((N[i][k] + (shift if i == k else 0)) * q[k] for k in range(4)) for i in range(4)]
        nq = _norm(q)
        q = [v / nq for v in q]
    R = _from_quat(q)
    t = _sub(md, _mv(R, ms))
    return R, t


def _reference_frame(points, tag):
    """T_world_reference of the reference tag (refplane_t.lcm: origin its centre, x from corner 0 to 1, y from
    corner 3 to 0, z = x cross y) from the truth's corners: (R_world_ref, origin)."""
    c = [points[f"{tag}:{k}"] for k in range(4)]
    x = _sub(c[1], c[0])
    x = [v / _norm(x) for v in x]
    y0 = _sub(c[0], c[3])
    d = sum(a * b for a, b in zip(y0, x))
    y = [a - d * b for a, b in zip(y0, x)]
    y = [v / _norm(y) for v in y]
    z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]]
    origin = [sum(p[i] for p in c) / 4 for i in range(3)]
    return _tr([x, y, z]), origin


def refplane_rows(out, logs, result):
    """The service's last reference-plane solve: status, and when metric (calibrated rig: docs/math.md §B.14) the
    world tags' corner error in mm and the cameras against the truth, in the reference tag's frame (no alignment:
    the frame is part of refplane_t), and against the planar solution's cameras (fitted rigid transform rig ->
    reference frame; the component along the motion axis is left out, the planar solution leaves each camera's
    height free, docs/math.md §D.3)."""
    rp = logs.get("last_refplane")
    if not rp:
        return None
    rows = [("refplane solves OK / published", f"{logs.get('refplane_ok', 0)} / {logs.get('refplane_messages', 0)}", None),
            ("refplane last solve: status / frame / units",
             f"{rp.get('status')} / {rp.get('frame_kind')} / {rp.get('units')}", None)]
    checks, bounds = {}, {}
    truth = load(os.path.join(out, "rig", "groundtruth.json")) or {}
    world = truth.get("world", {})
    tpts, tag = world.get("points", {}), world.get("reference_tag")
    if rp.get("frame_kind") != "metric" or tag is None or f"{tag}:0" not in tpts:
        return {"rows": rows, "checks": checks, "bounds": bounds}
    R_wr, o = _reference_frame(tpts, tag)
    R_rw = _tr(R_wr)
    to_ref = lambda p: _mv(R_rw, _sub(p, o))  # noqa: E731
    est, tru = [], []
    for pid, x in rp.get("points", {}).items():
        if "@" in pid or pid.endswith(":c") or pid not in tpts:
            continue  # object points of keyframes, tag centres
        est.append(x)
        tru.append(to_ref(tpts[pid]))
    if len(est) >= 3:
        # In the published frame (fixed by the reference tag's 4 corners alone: its own error included), and
        # after the best rigid motion over all world-tag corners (the reconstruction's shape, metric scale kept).
        errs = [_norm(_sub(a, b)) for a, b in zip(est, tru)]
        rms = math.sqrt(sum(e * e for e in errs) / len(errs))
        R, t = _rigid_fit(est, tru)
        fit = [_norm(_sub([u + w for u, w in zip(_mv(R, a), t)], b)) for a, b in zip(est, tru)]
        rms_fit = math.sqrt(sum(e * e for e in fit) / len(fit))
        rows.append((f"refplane world-tag corners vs truth ({len(errs)}), reference-tag frame: RMS / max",
                     f"{1000 * rms:.2f} / {1000 * max(errs):.2f} mm", None))
        rows.append(("refplane world-tag corners vs truth, rigidly aligned: RMS / max",
                     f"{1000 * rms_fit:.2f} / {1000 * max(fit):.2f} mm", REFPLANE_CORNER_RMS_MM_MAX))
        checks["refplane_corner_rms_mm"] = 1000 * rms_fit
        bounds["refplane_corner_rms_mm"] = REFPLANE_CORNER_RMS_MM_MAX
    tcams = {c["id"]: c for c in truth.get("cameras", []) if c.get("T_camera_world")}
    pcams = {c["id"]: c for c in result.get("cameras", []) if c.get("T_camera_rig")}
    pos, ori, pairs = [], [], []
    for v in rp.get("views", []):
        T = _mat(v.get("T_camera_world", []))
        if len(T) != 4 or T[3][3] != 1:
            continue
        tc = tcams.get(v["camera"])
        if tc:  # truth in the reference frame: T_camera_ref = T_camera_world T_world_ref
            Rt = _mul(_rot(_mat(tc["T_camera_world"])), R_wr)
            ori.append(_angle_deg(_mul(_rot(T), _tr(Rt))))
            pos.append(_norm(_sub(_centre(T), to_ref(_centre(_mat(tc["T_camera_world"]))))))
        if v["camera"] in pcams:
            pairs.append((T, _mat(pcams[v["camera"]]["T_camera_rig"])))
    if pos:
        rows.append(("refplane cameras vs truth: worst position / orientation",
                     f"{1000 * max(pos):.1f} mm / {max(ori):.3f} deg", None))
    if len(pairs) >= 2 and result.get("model") == "perspective":
        # R_ref_rig per camera = R_camera_ref^T R_camera_rig, averaged (quaternions, signs aligned).
        qs = [_quat(_mul(_tr(_rot(a)), _rot(b))) for a, b in pairs]
        q = [0.0] * 4
        for qi in qs:
            sgn = 1 if sum(x * y for x, y in zip(qi, qs[0])) >= 0 else -1
            q = [x + sgn * y for x, y in zip(q, qi)]
        R = _from_quat(q)
        axis = _mv(R, result.get("axis", [0, 0, 1]))
        axis = [a / _norm(axis) for a in axis]
        perp = lambda d: _sub(d, [sum(x * y for x, y in zip(d, axis)) * a for a in axis])  # noqa: E731
        ds = [perp(_sub(_centre(a), _mv(R, _centre(b)))) for a, b in pairs]
        t = [sum(d[i] for d in ds) / len(ds) for i in range(3)]
        dpos = [_norm(_sub(d, t)) for d in ds]
        dori = [_angle_deg(_mul(_rot(a), _tr(_mul(_rot(b), _tr(R))))) for a, b in pairs]
        rows.append((f"refplane vs planar cameras ({len(pairs)}): worst position (across the axis) / orientation",
                     f"{1000 * max(dpos):.1f} mm / {max(dori):.3f} deg", None))
    elif result.get("model") == "perspective":
        rows.append(("refplane vs planar cameras", f"n/a ({len(pairs)} camera(s) in both)", None))
    return {"rows": rows, "checks": checks, "bounds": bounds}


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
        *([] if "camera_position_max_mm" in BOUNDS else [camera_pose_row(ev, cam_rel)]),  # metric rig: rows below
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
    if "camera_position_max_mm" in BOUNDS:  # the metric rig
        metric = metric_rows(ev, result, detection_noise_floor(out))
        rows += metric["rows"]
        checks.update(metric["checks"])
        bounds.update(metric["bounds"])
    clocks = clock_offset_rows(out, result)
    if clocks:
        rows += clocks["rows"]
        checks.update(clocks["checks"])
        bounds.update(clocks["bounds"])
    ref = refplane_rows(out, logs, result)
    if ref:
        rows += ref["rows"]
        checks.update(ref["checks"])
        bounds.update(ref["bounds"])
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
