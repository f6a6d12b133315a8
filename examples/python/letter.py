"""Learn a LASA letter with a DMP, run the paper's task 3 (draw, then erase) in eda's simulator,
and plot both with matplotlib when it is installed.

    pip install ./python            # once, from the repository's root
    python examples/python/letter.py [--out letter.png]
"""

import argparse
import pathlib

import numpy as np

import eda

REPO = pathlib.Path(__file__).resolve().parents[2]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="letter.png", help="where to save the figure")
    args = parser.parse_args()

    # learn the G of the LASA dataset (positions in mm) and roll it out
    data = np.loadtxt(REPO / "data/lasa/GShape_1.csv", delimiter=",", skiprows=1)
    t, x = data[:, 0], data[:, 1:3]
    dmp = eda.Dmp.learn(t, x, n_basis=100, smooth_window_s=0.165)
    tr, xr, _, _ = dmp.rollout(dt=0.001)
    print(f"learned {dmp.dim} coordinates over tau = {dmp.tau:.2f} s; {len(tr)} rollout samples")

    # the paper's task 3: the arm draws the G with a pen, then erases it
    run = eda.Task.load(REPO / "tasks/task3_draw_erase.toml").run()
    for phase, metrics in run.metrics.items():
        picked = {k: round(v, 4) for k, v in metrics.items() if k.startswith(("ink", "contact_force_mean", "tracking_rms"))}
        print(phase, picked)
    log = run.log

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure (pip install matplotlib)")
        return
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.5))
    a.plot(x[:, 0], x[:, 1], lw=4, alpha=0.3, label="demonstration")
    a.plot(xr[:, 0], xr[:, 1], lw=1, label="DMP rollout")
    a.set_aspect("equal")
    a.set_title("LASA G (mm)")
    a.legend()
    drawing = log["phase"] == 0
    b.plot(log["p0_x_m"][drawing], log["p0_y_m"][drawing], lw=1, label="virtual p0")
    b.plot(log["p_x_m"][drawing], log["p_y_m"][drawing], lw=1, label="pen tip p")
    b.set_aspect("equal")
    b.set_title("task 3, drawing (m)")
    b.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"figure written to {args.out}")


if __name__ == "__main__":
    main()
