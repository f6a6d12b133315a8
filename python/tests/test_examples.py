"""The examples in examples/python run, and say what they should."""

import importlib.util
import pathlib

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def load(name):
    spec = importlib.util.spec_from_file_location(name, REPO / "examples/python" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_gain_sweep_steps_the_simulator_and_a_stiffer_arm_tracks_better(tmp_path):
    sweep = load("sweep")
    out = tmp_path / "sweep.png"
    results = sweep.main(["--seconds", "1.5", "--out", str(out)])
    errors = [results[k][2] for k in sweep.STIFFNESS]
    assert all(np.isfinite(errors)) and errors == sorted(errors, reverse=True), errors
    # the path is the flange's over the whole run, the virtual circle of radius 3 cm
    path, virtual, _ = results[sweep.STIFFNESS[-1]]
    assert path.shape == virtual.shape == (1500, 3)
    assert np.ptp(virtual[:, 0]) == 0.0
    assert np.ptp(virtual[:, 1]) == pytest.approx(0.06, abs=1e-6)
    assert np.ptp(virtual[:, 2]) == pytest.approx(0.06, abs=1e-6)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        pytest.skip("NOTICE: matplotlib is not installed; the sweep's figure is not checked")
    assert out.stat().st_size > 10_000
