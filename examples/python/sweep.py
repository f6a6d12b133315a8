"""Your own controller on eda's simulated arm: step it from Python, sweep a gain, plot.

The loop is eda's run loop from Python: `Sim.read` gives the time, the measured q and the
q̇ estimate; `Controller.step` is the impedance (here the paper's task 2: a circle in the yz
plane at 1.5 Hz); `Sim.step` commands the torque for one millisecond. For each stiffness the
script reports the tracking error of the flange against its virtual circle, and plots the
paths with matplotlib when it is installed.

    pip install ./python            # once, from the repository's root
    python examples/python/sweep.py [--out sweep.png] [--seconds 2]
"""

import argparse
import pathlib

import numpy as np

import eda

REPO = pathlib.Path(__file__).resolve().parents[2]
STIFFNESS = [200.0, 400.0, 800.0, 1600.0]  # N/m, translational, each axis


RADIUS, OMEGA = 0.03, 3 * np.pi  # the paper's task 2: 3 cm at 1.5 Hz


def track(task, k, seconds):
    """Step the task's simulated arm under a controller of stiffness k; the flange's path and
    the virtual one, both (N, 3)."""
    sim = eda.Sim(task)
    start = sim.state.tool_position
    centre = start - [0.0, RADIUS, 0.0]  # the circle passes through where the flange starts
    c = eda.Controller(task.model)
    c.add_joint_damping(1.0)
    # the same circle as task files give it: a constant and an oscillation, summed
    c.add_position(
        "flange",
        k,
        2 * np.sqrt(k) * 0.7 * 2,  # about a 0.7 damping ratio for a few kg at the flange
        trajectory=[
            {"type": "constant", "position_m": centre.tolist()},
            {"type": "oscillation", "plane": "yz", "radius_m": RADIUS, "omega_rad_s": OMEGA},
        ],
    )
    r0 = task.model.frame_pose(sim.state.q, "flange")[:3, :3]
    c.add_orientation("flange", 50.0, 5.0, r0)
    path, times = [], []
    for _ in range(int(seconds / sim.period_s)):
        t, q, qd = sim.read()
        state = sim.step(c.step(t, q, qd))
        path.append(state.tool_position)
        times.append(state.t)
    # the virtual circle at the same times, from eda's own primitive
    virtual = centre + eda.oscillation(np.array(times), RADIUS, OMEGA, plane="yz")[0]
    return np.array(path), virtual


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="sweep.png", help="where to save the figure")
    parser.add_argument("--seconds", type=float, default=2.0, help="robot time per stiffness")
    args = parser.parse_args(argv)
    task = eda.Task.load(REPO / "tasks/task2_rhythmic.toml")
    results = {}
    for k in STIFFNESS:
        path, virtual = track(task, k, args.seconds)
        error = np.linalg.norm(path - virtual, axis=1)
        late = error[len(error) // 2 :]  # after the first second: the steady circle
        results[k] = (path, virtual, float(np.sqrt(np.mean(late**2))))
        print(f"K = {k:6.0f} N/m: RMS tracking error {1e3 * results[k][2]:.2f} mm")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure (pip install matplotlib)")
        return results
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.5))
    for k, (path, virtual, _) in results.items():
        ax.plot(path[:, 1], path[:, 2], label=f"K = {k:.0f} N/m")
    ax.plot(virtual[:, 1], virtual[:, 2], "k--", lw=1, label="virtual circle")
    ax.set(xlabel="y (m)", ylabel="z (m)", title="The flange's path", aspect="equal")
    ax.legend(fontsize=8)
    bx.plot(list(results), [1e3 * r[2] for r in results.values()], "o-")
    bx.set(xscale="log", xlabel="stiffness K (N/m)", ylabel="RMS tracking error (mm)",
           title="Tracking error against stiffness")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"figure: {args.out}")
    return results


if __name__ == "__main__":
    main()
