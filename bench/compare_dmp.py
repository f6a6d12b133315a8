"""movement_primitives side by side with eda's DMP benches, on the same demonstration.

The demonstration is the repository's LASA Angle_1 (data/lasa) resampled to P = 2331 samples and stretched to
tau = 7 s (the paper's drawing), learned with N = 100 weights; the rollout covers 7 s at 1 ms,
with the fastest of movement_primitives' step functions (euler-cython, rk4-cython, euler, rk4).
Run by bench/compare_dmp.sh, which runs eda's criterion benches in the same session and prints
the ratios. Reference tool only: nothing of it is used by eda.
"""
import json
import sys
import time

import numpy as np
from movement_primitives.dmp import DMP


def median_time(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(csv_path):
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    t, y = data[:, 0], data[:, 1:]
    ts = np.linspace(t[0], t[-1], 2331)
    ys = np.column_stack([np.interp(ts, t, y[:, d]) for d in range(y.shape[1])])
    T = (ts - ts[0]) * 7.0 / (ts[-1] - ts[0])
    dmp = DMP(n_dims=2, execution_time=7.0, dt=0.001, n_weights_per_dim=100, int_dt=0.001)
    learn = median_time(lambda: dmp.imitate(T, ys), 21)
    dmp.configure(start_y=ys[0], goal_y=ys[-1])
    # its rollout has a Python loop over the steps, each a compiled step function; every
    # documented step function is timed and the fastest is the baseline
    forms = {}
    for step in ("euler-cython", "rk4-cython", "euler", "rk4"):
        try:
            dmp.open_loop(run_t=7.0, step_function=step)
        except ValueError:
            continue  # not built on this install
        forms[step] = median_time(lambda: dmp.open_loop(run_t=7.0, step_function=step), 11)
    fastest = min(forms, key=forms.get)
    _, yr = dmp.open_loop(run_t=7.0, step_function=fastest)
    print(json.dumps({"learn_s": learn, "rollout_s": forms[fastest], "rollout_form": fastest,
                      "rollout_forms_s": forms, "rollout_samples": len(yr)}))


if __name__ == "__main__":
    main(sys.argv[1])
