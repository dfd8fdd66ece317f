"""The benchmark scripts run (they are run by hand, so nothing else would notice a break)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _module(name):
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("script", sorted(p.name for p in BENCHMARKS.glob("bench_*.py")))
def test_every_benchmark_parses_its_arguments(script):
    out = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0 and out.stdout.startswith("usage:"), out.stderr[-500:]


@pytest.mark.slow
def test_the_report_breakdown_times_every_phase():
    """It called write_reports with its arguments swapped, and timed only the figures' bytes."""
    phases = _module("bench_report")._breakdown()
    assert phases["of which drawing the figures"] > 1.0  # 17 figures at least
    assert phases["of which drawing the animations"] > 0.2
    assert phases["total"] > sum(v for k, v in phases.items() if k.startswith("of which"))
    assert any(k.startswith("closed loop") for k in phases)
