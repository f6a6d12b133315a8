"""Per-call and batch times of eda's Python package beside Pinocchio's Python bindings (FK +
Jacobian, RNEA, ABA) and movement_primitives (DMP learn, rollout), measured side by side in
one run. Medians of repeated timings, µs.

    pip install ./python pin movement-primitives
    python bench/python_bench.py
"""

import pathlib
import statistics
import time

import numpy as np

import eda

REPO = pathlib.Path(__file__).resolve().parents[1]
Q = np.array([0.1, 0.5, -0.3, -1.2, 0.4, 0.8, -0.2])
QD = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
TAU = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])


def median_us(f, calls=2000, repeats=7):
    f()
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            f()
        runs.append((time.perf_counter() - start) / calls * 1e6)
    return statistics.median(runs)


def main():
    m = eda.Model.iiwa14(armature=False)
    rows = []

    def fk_jac():
        m.frame_pose_and_jacobian(Q, "flange")

    rows.append(("FK + tool pose + tool Jacobian (one call)", median_us(fk_jac), None))
    rows.append(("RNEA", median_us(lambda: m.rnea(Q, QD, QD)), None))
    rows.append(("ABA", median_us(lambda: m.aba(Q, QD, TAU)), None))
    # 1000 distinct states: configurations uniform inside 90 % of the joint limits, velocities
    # and accelerations (or torques) uniform in [−1, 1]
    rng = np.random.default_rng(7)
    lo, hi = m.lower, m.upper
    Qs = 0.9 * (lo + (hi - lo) * rng.random((1000, 7)))
    Vs, As = rng.uniform(-1, 1, (1000, 7)), rng.uniform(-1, 1, (1000, 7))
    batch = [
        ("RNEA, batch of 1000 (per configuration)", median_us(lambda: m.rnea_batch(Qs, Vs, As), calls=20) / 1000),
        ("ABA, batch of 1000 (per configuration)", median_us(lambda: m.aba_batch(Qs, Vs, As), calls=20) / 1000),
        ("Jacobian, batch of 1000 (per configuration)", median_us(lambda: m.frame_jacobian_batch(Qs, "flange"), calls=20) / 1000),
    ]
    try:
        import pinocchio as pin

        model = pin.buildModelFromUrdf(str(REPO / "models/iiwa14.urdf"))
        data = model.createData()
        fid = model.getFrameId("iiwa_link_7")

        # each row in both of Pinocchio's correct forms, the faster the baseline
        def pin_fk_jac_frame():
            pin.forwardKinematics(model, data, Q)
            pin.updateFramePlacement(model, data, fid)
            pin.computeFrameJacobian(model, data, Q, fid, pin.LOCAL_WORLD_ALIGNED)

        def pin_fk_jac_joints():
            pin.computeJointJacobians(model, data, Q)
            pin.updateFramePlacement(model, data, fid)
            pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)

        def aba(convention):
            return lambda: pin.aba(model, data, Q, QD, TAU, convention)

        pin_rows = [
            min(median_us(pin_fk_jac_frame), median_us(pin_fk_jac_joints)),
            median_us(lambda: pin.rnea(model, data, Q, QD, QD)),
            min(median_us(aba(pin.Convention.WORLD)), median_us(aba(pin.Convention.LOCAL))),
        ]
        rows = [(name, t, p) for (name, t, _), p in zip(rows, pin_rows)]
    except ImportError:
        print("Pinocchio's Python bindings are not installed (pip install pin): eda alone")
    print("| work | eda (Python) µs | Pinocchio (Python) µs | ratio |")
    print("|---|---|---|---|")
    for name, t, p in rows:
        print(f"| {name} | {t:.2f} | {'' if p is None else f'{p:.2f}'} | {'' if p is None else f'{t / p:.2f}'} |")
    for name, t in batch:
        print(f"| {name} | {t:.3f} | | |")

    data = np.loadtxt(REPO / "data/lasa/Angle_1.csv", delimiter=",", skiprows=1)
    t = np.linspace(0.0, 7.0, 2331)
    x = np.stack([np.interp(t, np.linspace(0, 7, len(data)), data[:, k]) for k in (1, 2)], axis=1)
    learn = median_us(lambda: eda.Dmp.learn(t, x, n_basis=100), calls=5) / 1000
    dmp = eda.Dmp.learn(t, x, n_basis=100)
    roll = median_us(lambda: dmp.rollout(dt=7.0 / 2330), calls=5) / 1000
    line = f"| DMP learn (P = 2331, N = 100) | {learn:.2f} ms |"
    line2 = f"| DMP rollout (2331 steps) | {roll:.2f} ms |"
    try:
        from movement_primitives.dmp import DMP

        mp = DMP(n_dims=2, execution_time=7.0, dt=7.0 / 2330, n_weights_per_dim=100)
        mp_learn = median_us(lambda: mp.imitate(t, x), calls=5) / 1000
        mp.imitate(t, x)
        # the fastest of its step functions (its compiled Euler step on a standard install)
        mp_roll = min(median_us(lambda: mp.open_loop(step_function=f), calls=5) for f in ("euler-cython", "rk4-cython")) / 1000
        line += f" {mp_learn:.2f} ms | {learn / mp_learn:.2f} |"
        line2 += f" {mp_roll:.2f} ms | {roll / mp_roll:.2f} |"
    except ImportError:
        print("movement_primitives is not installed (pip install movement-primitives): eda alone")
    print("| work | eda (Python) | movement_primitives | ratio |")
    print("|---|---|---|---|")
    print(line)
    print(line2)


if __name__ == "__main__":
    main()
