"""MuJoCo's cost of 1 ms of robot time on eda's iiwa14, beside eda's simulator bench
(`sim_1ms_pen_pressed_on_table` in crates/eda-sim/benches/sim.rs).

MuJoCo reads models/iiwa14.urdf (the same masses, inertias and joints); a sphere of 5 mm at a
pen's tip 0.2 m beyond the flange presses on a table, as in eda's bench. The whole loop runs
inside MuJoCo's C (its fastest path: `mj_step(model, data, nstep)`; no Python per step): gravity
compensation by body `gravcomp`, and per joint a position actuator (kp 400 N·m/rad, kv 20
N·m·s/rad) that holds the arm with the pen 1 cm into the table; the rotors' reflected inertia
as eda's model has it. Timestep 1 ms, the
semi-implicit Euler integrator (eda's), one step per millisecond. Medians of bursts of 1000
steps, µs per step, with the pen pressed and with the table removed. Reference tool only.

    pip install mujoco
    python bench/mujoco_step.py
"""

import pathlib
import statistics
import time

import mujoco
import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
Q0 = np.array([0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0])


def build(table):
    spec = mujoco.MjSpec.from_file(str(REPO / "models/iiwa14.urdf"))
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    for body in spec.bodies:
        body.gravcomp = 1.0
    # Drake's reflected rotor inertia, as eda's iiwa14 applies it (crates/eda, Model::iiwa14)
    g1, g5, g6 = 160**2 * 1.321e-4, 100**2 * 1.321e-4, 160**2 * 4.54e-5
    for j, armature in enumerate([g1, g1, g1, g1, g5, g6, g6], start=1):
        spec.joint(f"iiwa_joint_{j}").armature = armature
    last = spec.body("iiwa_link_7")
    # the flange is 0.045 m beyond link 7 (the URDF's fixed joint), the pen 0.2 m beyond it
    last.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.005, 0, 0], pos=[0, 0, 0.245], mass=0)
    for j in range(1, 8):
        spec.add_actuator(
            name=f"a{j}",
            target=f"iiwa_joint_{j}",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gainprm=[400.0] + [0.0] * 9,
            biasprm=[0.0, -400.0, -20.0] + [0.0] * 7,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        )
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = Q0
    mujoco.mj_forward(model, data)
    tip = data.geom_xpos[model.ngeom - 1].copy()
    if table:
        # the table 1 cm above the pen's tip at q0: the position actuators press it down
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.01], pos=[0, 0, tip[2] + 0.01])
        model = spec.compile()
        data = mujoco.MjData(model)
    data.qpos[:] = Q0
    data.ctrl[:] = Q0
    return model, data


def per_step_us(model, data, burst=1000, repeats=21):
    mujoco.mj_step(model, data, nstep=2000)  # settle: the pen on the table
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        mujoco.mj_step(model, data, nstep=burst)
        runs.append((time.perf_counter() - start) / burst * 1e6)
    return statistics.median(runs), data.ncon


def main():
    print(f"MuJoCo {mujoco.__version__}, 1 ms per step (Euler), median µs per step")
    for table in (True, False):
        model, data = build(table)
        us, ncon = per_step_us(model, data)
        force = np.zeros(6)
        if ncon:
            mujoco.mj_contactForce(model, data, 0, force)
        what = "pen pressed on the table" if table else "no table"
        print(f"{what:<26} {us:7.3f} µs  (contacts {ncon}, normal force {force[0]:.1f} N)")
        assert (ncon > 0) == table, "the pen must touch the table, and only when there is one"


if __name__ == "__main__":
    main()
