#!/usr/bin/env python3
"""The demo's ground truth on the run's clock: the rendered truth (rig/groundtruth.json, recording clock) shifted
by the capture daemons' --shift-utime, with the object's pose interpolated at the times of the published
trajectory (the service resamples every camera on its reference grid), so that rigrecon-eval, which matches
frames by utime, scores every published frame. Cameras, points and clock offsets are unchanged.
With SERVICE_RIG.yaml (the rig YAML the service ran with): the service's rig clock is its first camera's clock
minus that camera's configured clock_offset_us, so the truth moves by the difference to the true offset (the
demo does not tell the service the offsets, docs/math.md §D.4).
usage: demo_truth.py RIG_TRUTH.json SHIFT_US PLANAR_RESULT.json OUT.json [SERVICE_RIG.yaml]
"""
import bisect
import json
import math
import re
import sys


def configured_first_offset(rig_yaml):
    """(id, clock_offset_us) of the first camera of a rig YAML written by rigrecon-synth."""
    text = open(rig_yaml, encoding="utf-8").read()
    m = re.search(r"^\s*-\s*id:\s*\"?([^\"\s]+)\"?(.*?)(?=^\s*-\s*id:|\Z)", text, re.M | re.S)
    if not m:
        return None, 0
    off = re.search(r"clock_offset_us:\s*(-?[0-9]+)", m.group(2))
    return m.group(1), int(off.group(1)) if off else 0


def main():
    truth_path, shift, result_path, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
    truth = json.load(open(truth_path, encoding="utf-8"))
    if len(sys.argv) > 5:
        cam, configured = configured_first_offset(sys.argv[5])
        true = {c["id"]: c.get("clock_offset_us", 0) for c in truth.get("cameras", [])}
        shift += true.get(cam, 0) - configured
    result = json.load(open(result_path, encoding="utf-8"))
    frames = truth["object"]["frames"]
    times = [f["utime"] + shift for f in frames]
    out_frames = []
    for rf in result.get("frames", []):
        u = rf["utime"]
        i = bisect.bisect_left(times, u)
        if i >= len(times) or (i == 0 and times[0] != u):
            continue  # outside the rendered interval
        if times[i] == u:
            a, t = frames[i]["angle"], frames[i]["t"]
        else:
            w = (u - times[i - 1]) / (times[i] - times[i - 1])
            a = (1 - w) * frames[i - 1]["angle"] + w * frames[i]["angle"]
            t = [(1 - w) * frames[i - 1]["t"][k] + w * frames[i]["t"][k] for k in range(2)]
        c, s = math.cos(a), math.sin(a)
        out_frames.append({"utime": u, "angle": a, "t": t,
                           "T_world_object": [[c, -s, 0, t[0]], [s, c, 0, t[1]], [0, 0, 1, 0], [0, 0, 0, 1]]})
    truth["object"]["frames"] = out_frames
    truth["demo_clock_shift_us"] = shift
    with open(out_path, "w", encoding="utf-8") as fh:
        json.dump(truth, fh, indent=1)
    print(f"demo: ground truth on the run's clock ({len(out_frames)} frames at the published times) -> {out_path}")


if __name__ == "__main__":
    main()
