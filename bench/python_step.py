"""A Python loop stepping eda's simulated arm with a Python-built controller, per tick:
`Sim.read`, `Controller.step`, `Sim.step` (the loop of `eda run`, from Python). Beside it, when
`mujoco` is installed, MuJoCo's Python `mj_step` on the same arm (models/iiwa14.urdf, loaded by
MuJoCo's URDF compiler) with a Python-side joint damping torque: the same kind of loop.

    python bench/python_step.py [TICKS]        (default 20 000, the median of 7 repeats)
"""

import pathlib
import statistics
import sys
import time

import numpy as np

import eda

REPO = pathlib.Path(__file__).resolve().parents[1]
TICKS = int(sys.argv[1]) if len(sys.argv) > 1 else 20_000
Q0 = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0]
R0 = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])


def eda_loop():
    model = eda.Model.iiwa14()
    p0 = model.frame_pose(Q0, "flange")[:3, 3] + [0.01, 0.0, 0.0]
    c = eda.Controller(model)
    c.add_joint_damping(1.0)
    c.add_position("flange", [800.0, 800.0, 400.0], 80.0, p0=p0)
    c.add_orientation("flange", 50.0, 5.0, R0)
    sim = eda.Sim(model, q=Q0)

    def run():
        sim.reset()
        start = time.perf_counter()
        for _ in range(TICKS):
            t, q, qd = sim.read()
            sim.step(c.step(t, q, qd))
        return (time.perf_counter() - start) / TICKS

    return run


def mujoco_loop():
    try:
        import mujoco
    except ImportError:
        return None
    m = mujoco.MjModel.from_xml_path(str(REPO / "models/iiwa14.urdf"))
    m.opt.timestep = 0.001
    d = mujoco.MjData(m)

    def run():
        mujoco.mj_resetData(m, d)
        d.qpos[:] = Q0
        start = time.perf_counter()
        for _ in range(TICKS):
            d.qfrc_applied[:] = d.qfrc_bias - 1.0 * d.qvel  # gravity compensated, joint damping
            mujoco.mj_step(m, d)
        return (time.perf_counter() - start) / TICKS

    return run


def median_us(run):
    run()  # warm
    return 1e6 * statistics.median(run() for _ in range(7))


e = median_us(eda_loop())
print(f"eda: Sim.read + Controller.step + Sim.step: {e:.2f} µs a tick ({TICKS} ticks, median of 7)")
mj = mujoco_loop()
if mj is None:
    print("mujoco: not installed (pip install mujoco)")
else:
    m = median_us(mj)
    print(f"mujoco: qfrc_applied + mj_step: {m:.2f} µs a tick; eda / mujoco = {e / m:.2f}")
