"""The command line for robot description files (URDF, MJCF): ``gazectl info FILE.urdf`` and
``gazectl ik --model FILE.urdf ...`` for a pan-tilt head (heads with eyes go through the usual
``gazectl ik`` path)."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from pathlib import Path
from typing import Any, List

import numpy as np

ROBOT_SUFFIXES = (".urdf", ".xml", ".mjcf")


def is_robot_file(spec: Any) -> bool:
    """True for a path ending in .urdf, .xml or .mjcf."""
    return isinstance(spec, str) and Path(spec).suffix.lower() in ROBOT_SUFFIXES


def load(spec: str, eye: str) -> Any:
    """The LoadedHead of a URDF (or MJCF, by its .xml/.mjcf suffix) file, one eye."""
    from .urdf import load_mjcf, load_urdf

    loader = load_urdf if Path(spec).suffix.lower() == ".urdf" else load_mjcf
    return loader(spec, eye=eye)


def cmd_info_robot(path: str, eye: str) -> int:
    """``gazectl info FILE.urdf``: what was recognised, the conditions measured, the joints."""
    loaded = load(path, eye)
    head = loaded.head
    print(loaded.recognition.describe())
    print(repr(head))
    names = head.joint_names if hasattr(head, "joint_names") else ()
    for i, name in enumerate(names):
        j = head.joint(i)
        print(f"  {name:18s} [{math.degrees(j['lower']):7.1f}, {math.degrees(j['upper']):7.1f}] deg, "
              f"{math.degrees(j['velocity_limit']):6.0f} deg/s, {j['effort_limit']:.3g} N m, link {j['mass']:.4g} kg")
    return 0


def cmd_ik_pan_tilt(args: argparse.Namespace, head: Any, targets: np.ndarray) -> int:
    """``gazectl ik --model FILE.urdf`` for a pan-tilt head: pan, tilt, status, gaze error, distance."""
    measured = None
    if args.neck is not None:
        vals = [float(s) for s in args.neck.replace(";", ",").split(",") if s.strip()]
        if len(vals) != 2:
            raise ValueError(f"--neck for a pan-tilt head is 'pan,tilt', got {args.neck!r}")
        measured = np.radians(vals) if args.degrees_in else np.array(vals)
    res = head.solve_batch(targets, measured)
    k = 180.0 / math.pi if args.degrees else 1.0
    unit = "deg" if args.degrees else "rad"
    cols = ["x", "y", "z"] + [f"{n}_{unit}" for n in head.joint_names] + ["status", "limited", f"gaze_error_{unit}",
                                                                            "distance_m"]
    rows: List[list] = []
    for i in range(len(res)):
        r = res[i]
        rows.append([float(v) for v in targets[i]] + [float(v) * k for v in r.q] +
                    [r.status.label, "+".join(r.limited), r.gaze_error * k, r.distance])
    fmt = args.format or (Path(args.out).suffix.lstrip(".").lower() if args.out else "csv")
    if fmt not in ("csv", "json"):
        raise ValueError(f"--format must be 'csv' or 'json', got {fmt!r}")
    if fmt == "json":
        text = json.dumps({"model": head.name, "joints": list(head.joint_names),
                           "units": {"position": "m", "angle": unit}, "columns": cols,
                           "results": [dict(zip(cols, r)) for r in rows], "counts": res.counts()}, indent=2) + "\n"
    else:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{v:.12g}" if isinstance(v, float) else v for v in r])
        text = buf.getvalue()
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        counts = ", ".join(f"{k} {v}" for k, v in res.counts().items() if v)
        print(f"gazectl ik: {len(res)} targets on {head.name} (pan-tilt): {counts}; wrote {out}")
    else:
        sys.stdout.write(text)
    return 0
