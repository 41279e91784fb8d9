"""``gazectl adopt ROBOT.urdf|.xml --out DIR``: read a robot file, say what was recognised, write
an editable head config (``DIR/head.toml``, taken by ``--model`` everywhere), check the IK and the
closed loop (servo profile, Pinocchio and MuJoCo plants) and write a report with figures
(:mod:`gazectl.experiments.adopt`)."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_adopt_parser", "cmd_adopt"]


def add_adopt_parser(sub: Any) -> None:
    """``gazectl adopt``."""
    ad = sub.add_parser("adopt", help="a robot file (URDF/MJCF) to a checked head config: head.toml, report, figures")
    ad.add_argument("file", help="the robot description: a .urdf, or an MJCF .xml")
    ad.add_argument("--out", required=True, help="the folder to write (head.toml, report.md, report.json, figures/)")
    ad.add_argument("--force", action="store_true", help="write into --out even if it is not empty")
    ad.add_argument("--eye", default="right", choices=["right", "left"], help="a head with two eyes: the eye to use")
    ad.add_argument("--targets", type=int, default=2000, help="random IK targets to check (default 2000)")
    ad.add_argument("--seed", type=int, default=0, help="the IK targets' seed (default 0)")
    ad.add_argument("--plants", default="pinocchio,mujoco",
                    help="closed-loop plants, comma-separated: pinocchio, mujoco (default both)")
    ad.add_argument("--no-figures", action="store_true", help="skip the figures")
    ad.set_defaults(func=cmd_adopt)


def cmd_adopt(args: argparse.Namespace) -> int:
    from ..experiments.adopt import AdoptSettings, adopt

    plants = tuple(p.strip() for p in args.plants.split(",") if p.strip())
    bad = [p for p in plants if p not in ("pinocchio", "mujoco")]
    if bad or not plants:
        raise ValueError(f"--plants takes pinocchio and/or mujoco, got {args.plants!r}")
    if args.targets < 1:
        raise ValueError(f"--targets must be >= 1, got {args.targets}")
    settings = AdoptSettings(n_ik=args.targets, seed=args.seed, plants=plants)
    adopt(args.file, args.out, force=args.force, eye=args.eye, settings=settings, figures=not args.no_figures)
    return 0
