"""Shared pytest options. Raise the random case counts with ``--cases-scale`` (e.g. 10).

The numerical baselines (``benchmarks/baselines.py``) and the benchmark drivers are not part of the
installed package: the repository's ``benchmarks/`` folder is put on ``sys.path`` here, so tests
import them as top-level modules (``import baselines``, ``import bench_ik``).
"""

import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"
if str(BENCHMARKS) not in sys.path:
    sys.path.insert(0, str(BENCHMARKS))


def pytest_addoption(parser):
    parser.addoption(
        "--cases-scale",
        action="store",
        type=float,
        default=1.0,
        help="multiply the number of seeded random cases in property tests (default 1.0)",
    )


@pytest.fixture(scope="session")
def cases_scale(request) -> float:
    scale = float(request.config.getoption("--cases-scale"))
    if not scale > 0:
        raise pytest.UsageError(f"--cases-scale must be > 0, got {scale}")
    return scale


def scaled(n: int, scale: float) -> int:
    return max(1, int(round(n * scale)))
