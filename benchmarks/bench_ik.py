"""Gaze IK benchmark: gazectl (C++ core, Python call, batch) against numerical solvers, in one run.

    python benchmarks/bench_ik.py [--n 2000] [--baseline-n 300] [--out bench_ik.json]

Same as ``gazectl bench ik``; see gazectl/bench.py. Results are medians and tails; machines here
are shared, so read the ratios measured in the same run.
"""

import sys

from gazectl.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "ik", *sys.argv[1:]]))
