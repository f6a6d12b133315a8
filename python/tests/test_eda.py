"""eda from Python: the same numbers as the Rust library and the CLI, errors raised (never a
crash), the GIL released during long calls (the models against Pinocchio: test_pinocchio.py)."""

import gzip
import json
import os
import pathlib
import shutil
import subprocess
import threading
import time

import numpy as np
import pytest

import eda

REPO = pathlib.Path(__file__).resolve().parents[2]
Q = np.array([0.1, 0.5, -0.3, -1.2, 0.4, 0.8, -0.2])
QD = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
QDD = np.array([0.0, 0.1, 0.0, 0.1, 0.0, 0.1, 0.0])
TAU = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])


def eda_cli():
    """The `eda` binary built from this repository (EDA_BIN, or target/release, target/debug)."""
    for candidate in [os.environ.get("EDA_BIN"), REPO / "target/release/eda", REPO / "target/debug/eda"]:
        if candidate and pathlib.Path(candidate).exists():
            return str(candidate)
    target = os.environ.get("CARGO_TARGET_DIR")
    if target and (pathlib.Path(target) / "release/eda").exists():
        return str(pathlib.Path(target) / "release/eda")
    pytest.skip("NOTICE: no eda binary (cargo build --release -p eda-cli, or EDA_BIN): the CLI comparisons are skipped")


def test_dynamics_equal_the_rust_library_through_the_cli(tmp_path):
    states = tmp_path / "states.json"
    states.write_text(json.dumps([{"q": Q.tolist(), "qd": QD.tolist(), "qdd": QDD.tolist(), "tau": TAU.tolist()}]))
    out = subprocess.run([eda_cli(), "model", "--states", str(states), "--json"], capture_output=True, text=True, check=True)
    ref = json.loads(out.stdout)["states"][0]
    m = eda.Model.iiwa14()
    assert m.dof == 7 and m.joint_names[0] == "iiwa_joint_1" and m.revolute_chain
    np.testing.assert_allclose(m.crba(Q), np.array(ref["mass_matrix"]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.gravity(Q), ref["gravity"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.rnea(Q, QD, QDD), ref["rnea"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.aba(Q, QD, TAU), ref["aba"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.frame_jacobian(Q, "flange"), np.array(ref["frames"][0]["jacobian"]), rtol=0, atol=1e-12)


def test_the_algorithms_agree_with_each_other():
    m = eda.Model.iiwa14()
    # RNEA with the ABA acceleration gives the torque back; M from CRBA matches RNEA's columns
    qdd = m.aba(Q, QD, TAU)
    np.testing.assert_allclose(m.rnea(Q, QD, qdd), TAU, atol=1e-9)
    M = m.crba(Q)
    bias = m.rnea(Q, QD, np.zeros(7))
    for j in range(7):
        e = np.zeros(7)
        e[j] = 1.0
        np.testing.assert_allclose(m.rnea(Q, QD, e) - bias, M[:, j], atol=1e-9)
    # the Jacobian against finite differences of the pose
    J = m.frame_jacobian(Q)
    h = 1e-7
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = h
        dp = (m.frame_pose(Q + dq)[:3, 3] - m.frame_pose(Q - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(dp, J[:3, j], atol=1e-7)


def test_batches_equal_single_calls():
    m = eda.Model.iiwa14()
    rng = np.random.default_rng(3)
    Qs = rng.uniform(m.lower, m.upper, size=(50, 7))
    QDs = rng.normal(size=(50, 7))
    np.testing.assert_array_equal(m.rnea_batch(Qs, QDs, QDs)[7], m.rnea(Qs[7], QDs[7], QDs[7]))
    np.testing.assert_array_equal(m.aba_batch(Qs, QDs, QDs)[9], m.aba(Qs[9], QDs[9], QDs[9]))
    np.testing.assert_array_equal(m.gravity_batch(Qs)[3], m.gravity(Qs[3]))
    np.testing.assert_array_equal(m.crba_batch(Qs)[4], m.crba(Qs[4]))
    np.testing.assert_array_equal(m.frame_pose_batch(Qs)[5], m.frame_pose(Qs[5]))
    np.testing.assert_array_equal(m.frame_jacobian_batch(Qs, "iiwa_link_4")[6], m.frame_jacobian(Qs[6], "iiwa_link_4"))
    assert m.rnea_batch(Qs, QDs, QDs).shape == (50, 7) and m.crba_batch(Qs).shape == (50, 7, 7)


def test_bad_inputs_raise_and_never_crash():
    m = eda.Model.iiwa14()
    with pytest.raises(eda.EdaError, match="6 entries, expected 7"):
        m.gravity(np.zeros(6))
    with pytest.raises(eda.EdaError, match="NaN"):
        m.gravity([0, 0, float("nan"), 0, 0, 0, 0])
    with pytest.raises(eda.EdaError, match="no_such_frame"):
        m.frame_pose(Q, "no_such_frame")
    with pytest.raises(eda.EdaError, match="shape"):
        m.rnea_batch(np.zeros((3, 7)), np.zeros((4, 7)), np.zeros((3, 7)))
    # finite inputs whose result overflows
    with pytest.raises(eda.EdaError, match="aba: the result is not finite"):
        m.aba(Q, np.full(7, 1e308), np.zeros(7))
    huge = np.zeros((3, 7))
    huge[2] = 1e308
    with pytest.raises(eda.EdaError, match="row 2 is not finite"):
        m.rnea_batch(np.zeros((3, 7)), huge, np.zeros((3, 7)))
    with pytest.raises(eda.EdaError):
        eda.Model.from_urdf("/no/such.urdf")
    # sizes are bounded before anything is copied or allocated: an EdaError, never an abort
    with pytest.raises(eda.EdaError, match="at most 10000000 per call"):
        m.gravity_batch(np.broadcast_to(Q, (10**8, 7)))
    with pytest.raises(eda.EdaError, match="crba_batch's result"):
        m.crba_batch(np.broadcast_to(Q, (10**7, 7)))
    with pytest.raises(eda.EdaError, match="more than the 268435456"):
        eda.oscillation(np.broadcast_to(0.0, (10**8,)), 0.03, 6.0)
    with pytest.raises(eda.EdaError, match="duration"):
        eda.submovement(np.linspace(0, 1, 5), [0, 0, 0], [1, 0, 0], 0.0, -1.0)
    with pytest.raises(eda.EdaError, match="basis"):
        eda.submovement([0.0], [0, 0, 0], [1, 0, 0], 0.0, 1.0, basis="cubic")
    c = eda.Controller(m)
    # gains beyond a task file's largest, references that are not finite or outside the joint
    # limits, and a step whose torque would not be finite
    with pytest.raises(eda.EdaError, match="above the largest"):
        c.add_position("flange", np.eye(3) * 1e300, np.eye(3), p0=[0.5, 0, 0.5])
    with pytest.raises(eda.EdaError, match="p0 has NaN"):
        c.add_position("flange", np.eye(3) * 400, np.eye(3) * 40, p0=[float("nan"), 0, 0.5])
    with pytest.raises(eda.EdaError, match="outside its limits"):
        c.add_null_space_posture("flange", np.eye(7), np.eye(7), np.full(7, 1e300))
    c.add_position("flange", np.eye(3) * 400, np.eye(3) * 40, p0=[0.5, 0, 0.5])
    with pytest.raises(eda.EdaError, match="torque is not finite"):
        c.step(0.0, Q, np.full(7, 1e308))
    assert np.all(np.isfinite(c.step(0.0, Q, np.zeros(7))))
    with pytest.raises(eda.EdaError, match="symmetric"):
        c.add_joint_damping(np.triu(np.ones((7, 7))))
    with pytest.raises(eda.EdaError, match="rotation"):
        c.add_orientation("flange", np.eye(3), np.eye(3), np.ones((3, 3)))
    with pytest.raises(eda.EdaError):
        eda.Dmp.learn(np.arange(3.0), np.zeros((3, 2)))
    bad = (REPO / "crates/eda-cli/tests/corpus/tasks/stiffness-1e12.toml")
    with pytest.raises(eda.EdaError, match="stiffness") as e:
        eda.Task.load(bad)
    assert "stiffness-1e12.toml" in str(e.value)
    with pytest.raises(eda.EdaError, match="duraton_s"):
        eda.Task.from_toml('name = "x"\n[robot]\n[[phases]]\nname = "p"\nduraton_s = 1.0\n')


def test_from_toml_applies_the_calibration_file_as_load_does(tmp_path):
    text = (REPO / "tasks/task1_submovements.toml").read_text()
    text = text.replace("[robot]\n", '[robot]\ncalibration = "cal.toml"\n', 1)
    # a missing calibration file is refused, not ignored
    with pytest.raises(eda.EdaError, match="calibration"):
        eda.Task.from_toml(text, base_dir=tmp_path)
    (tmp_path / "cal.toml").write_text("[environment.sim]\narmature_scale = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\n")
    (tmp_path / "task.toml").write_text(text)
    given = eda.Task.from_toml(text, base_dir=tmp_path).run(time_scale=0.1)
    loaded = eda.Task.load(tmp_path / "task.toml").run(time_scale=0.1)
    plain = eda.Task.load(REPO / "tasks/task1_submovements.toml").run(time_scale=0.1)
    assert given.metrics == loaded.metrics
    assert given.metrics != plain.metrics


def test_every_corpus_task_is_refused_with_eda_checks_message():
    # the Python Task is prepared by the same constructor as every back end: each bad task file
    # of the corpus is refused (at load, or at check where the arm's start decides) with the
    # message `eda check` gives
    corpus = sorted((REPO / "crates/eda-cli/tests/corpus/tasks").glob("*.toml"))
    assert len(corpus) >= 30
    for f in corpus:
        cli = subprocess.run([eda_cli(), "check", str(f)], capture_output=True, text=True)
        assert cli.returncode == 2, f.name
        expected = cli.stderr.splitlines()[0].removeprefix("error: ")
        with pytest.raises(eda.EdaError) as e:
            eda.Task.load(f).check()
        assert str(e.value).splitlines()[0] == expected, f.name


def test_primitives_sum_into_the_papers_task_1_trajectory():
    t = np.linspace(0, 6, 601)
    p1, p2, p3 = np.array([0.6735, 0.1396, 0.2048]), np.array([0.6735, 0.3396, 0.4048]), np.array([0.6735, 0.4396, 0.3048])
    x1, v1 = eda.submovement(t, p1, p2, 0.5, 2.0)
    x2, v2 = eda.submovement(t, [0, 0, 0], p3 - p2, 1.5, 2.0)
    x0 = x1 + x2
    np.testing.assert_allclose(x0[-1], p3, atol=1e-12)
    np.testing.assert_allclose(x0[0], p1, atol=1e-12)
    # the velocity is the derivative of the position
    np.testing.assert_allclose(np.gradient(x0[:, 1], t), (v1 + v2)[:, 1], atol=2e-3)
    xc, _ = eda.oscillation(t, 0.03, 3 * np.pi, plane="yz")
    np.testing.assert_allclose(np.hypot(xc[:, 1], xc[:, 2]), 0.03, atol=1e-12)


def lasa(name="GShape_1"):
    data = np.loadtxt(REPO / "data/lasa" / f"{name}.csv", delimiter=",", skiprows=1)
    return data[:, 0], data[:, 1:3]


def test_a_dmp_learned_in_python_equals_one_learned_by_eda_learn(tmp_path):
    t, x = lasa()
    py = eda.Dmp.learn(t, x, n_basis=50)
    out = tmp_path / "model.json"
    subprocess.run([eda_cli(), "learn", str(REPO / "data/lasa/GShape_1.csv"), "-o", str(out), "--basis", "50"], check=True, capture_output=True)
    cli = eda.Dmp.load(out)
    assert json.loads(py.to_json()) == json.loads(cli.to_json())
    # save and load round trip, and the rollout reproduces the demonstration
    py.save(tmp_path / "again.json")
    again = eda.Dmp.load(tmp_path / "again.json")
    tr, xr, _, _ = again.rollout(dt=(t[-1] - t[0]) / (len(t) - 1))
    assert xr.shape[1] == 2 and abs(tr[-1] - again.tau) < 1e-9
    extent = np.ptp(x, axis=0).max()
    np.testing.assert_allclose(xr[-1], x[-1], atol=1e-3 * extent)


def test_a_rhythmic_dmp_repeats_its_period():
    # one period, its closing sample left out (the period is the span plus one step)
    t = np.linspace(0, 1, 200, endpoint=False)
    x = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], axis=1)
    r = eda.RhythmicDmp.learn(t, x)
    assert r.period == pytest.approx(1.0)
    _, xr, _, _ = r.rollout(0.005, 3.0)
    np.testing.assert_allclose(xr[200], xr[400], atol=1e-9)
    np.testing.assert_allclose(xr[200:400], x, atol=2e-2)


def test_a_controller_from_python_gives_the_papers_torque():
    m = eda.Model.iiwa14()
    c = eda.Controller(m)
    c.add_joint_damping(np.eye(7))
    pose = m.frame_pose(Q, "flange")
    c.add_position("flange", 800 * np.eye(3), 80 * np.eye(3), pose[:3, 3] + [0.01, 0, 0])
    c.add_orientation("flange", 50 * np.eye(3), 5 * np.eye(3), pose[:3, :3])
    tau = c.step(0.0, Q, QD)
    J = m.frame_jacobian(Q, "flange")
    v = J[:3] @ QD
    w = J[3:] @ QD
    f = 800 * np.array([0.01, 0, 0]) + 80 * (0 - v)
    expected = -QD + J[:3].T @ f + J[3:].T @ (-5 * w)
    np.testing.assert_allclose(tau, expected, atol=1e-9)


def test_a_task_run_from_python_gives_the_clis_metrics(tmp_path):
    task = REPO / "tasks/task1_submovements.toml"
    run = eda.Task.load(task).run(time_scale=0.5)
    assert run.fault is None
    assert set(run.log) >= {"t_s", "q1_rad", "p_x_m", "p0_x_m"}
    assert len(run.log["t_s"]) == 3000
    subprocess.run([eda_cli(), "run", str(task), "--time-scale", "0.5", "--report", "none", "--out", str(tmp_path)], check=True, capture_output=True)
    cli = json.loads((tmp_path / "task1-submovements/metrics.json").read_text())
    for k, v in cli["phases"][0]["metrics"].items():
        assert run.metrics["move"][k] == pytest.approx(v, rel=1e-12, abs=1e-15), k


def test_the_gil_is_released_during_a_task_run():
    task = eda.Task.load(REPO / "tasks/task3_draw_erase.toml")
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    thread = threading.Thread(target=count)
    thread.start()
    start = time.perf_counter()
    # the whole task (about 50 ms here): long enough for the counter to show a held GIL
    task.run(time_scale=1.0)
    elapsed = time.perf_counter() - start
    done.set()
    thread.join()
    during = [s for s in ticks if start <= s <= start + elapsed]
    # a held GIL keeps the counter out for the whole call (no bytecode runs to hand it over)
    assert elapsed > 0.02 and len(during) >= max(5, 0.2 * elapsed / 0.0011), (elapsed, len(during))


def test_a_controller_follows_a_trajectory_summed_in_numpy():
    m = eda.Model.iiwa14()
    pose = m.frame_pose(Q, "flange")
    t = np.linspace(0, 2, 201)
    x1, _ = eda.submovement(t, pose[:3, 3], pose[:3, 3] + [0.0, 0.1, 0.0], 0.0, 2.0)
    xc, _ = eda.oscillation(t, 0.02, 2 * np.pi, plane="yz")
    c = eda.Controller(m)
    c.add_position("flange", 800 * np.eye(3), np.zeros((3, 3)), times=t, positions=x1 + xc)
    # at rest at q, the spring pulls toward p0(1 s): K (p0 − p) mapped by Jᵀ
    tau = c.step(1.0, Q, np.zeros(7))
    J = m.frame_jacobian(Q, "flange")
    np.testing.assert_allclose(tau, J[:3].T @ (800 * ((x1 + xc)[100] - pose[:3, 3])), atol=1e-6)
    with pytest.raises(eda.EdaError, match="p0"):
        c.add_position("flange", np.eye(3), np.eye(3))


def test_the_extension_is_built_for_the_stable_abi():
    """One wheel serves every CPython from 3.9 (pyo3's abi3-py39): the extension is named for the
    stable ABI, not for this interpreter."""
    import sys
    import sysconfig

    import eda._eda as ext

    name = pathlib.Path(ext.__file__).name
    if sys.platform.startswith("win"):
        assert name.endswith(".pyd"), name
    else:
        assert name.endswith(".abi3.so"), name
        # not the interpreter's own suffix (cpython-311-x86_64-linux-gnu.so here)
        assert not name.endswith(sysconfig.get_config_var("EXT_SUFFIX")), name


def test_a_saved_run_has_the_files_of_eda_run(tmp_path):
    task = REPO / "tasks/task1_submovements.toml"
    run = eda.Task.load(task).run(time_scale=0.2)
    folder = run.save(tmp_path / "py")
    assert pathlib.Path(folder) == tmp_path / "py" / "task1-submovements"
    subprocess.run([eda_cli(), "run", str(task), "--time-scale", "0.2", "--out", str(tmp_path / "cli")], check=True, capture_output=True)
    cli = tmp_path / "cli" / "task1-submovements"
    names = sorted(p.name for p in cli.iterdir())
    assert sorted(p.name for p in pathlib.Path(folder).iterdir()) == names
    assert {"log.csv", "record.json", "metrics.json", "report.html", "path.svg", ".eda-run"} <= set(names)
    # the same run: the same log to the byte, the same outcome
    assert (cli / "log.csv").read_bytes() == (pathlib.Path(folder) / "log.csv").read_bytes()
    outcomes = [json.loads((f / "metrics.json").read_text()) for f in (cli, pathlib.Path(folder))]
    for o in outcomes:  # the wall-clock time is each run's own
        assert o.pop("wall_time_s") > 0 and o.pop("faster_than_real_time") > 0
    assert outcomes[0] == outcomes[1]
    page = (pathlib.Path(folder) / "report.html").read_text()
    assert "task1-submovements" in page and "checks pass" in page
    # compressed, as --gzip-logs: log.csv.gz holds the same bytes, and no log.csv is left
    gz = tmp_path / "gz" / "task1-submovements"
    assert pathlib.Path(run.save(tmp_path / "gz", report="none", gzip_logs=True)) == gz
    assert (gz / "log.csv.gz").exists() and not (gz / "log.csv").exists()
    assert gzip.decompress((gz / "log.csv.gz").read_bytes()) == (cli / "log.csv").read_bytes()
    # saved again: replaced; with less: the figures of the earlier save stay, the log is new
    assert run.save(tmp_path / "py", report="none") == folder
    # refusals: a folder that is not eda's, one that holds the task, a report level unknown
    theirs = tmp_path / "theirs" / "task1-submovements"
    theirs.mkdir(parents=True)
    (theirs / "notes.txt").write_text("mine")
    with pytest.raises(eda.EdaError, match="not a run folder of eda's"):
        run.save(tmp_path / "theirs")
    assert (theirs / "notes.txt").read_text() == "mine" and not (theirs / "log.csv").exists()
    home = tmp_path / "home" / "task1-submovements"
    home.mkdir(parents=True)
    (home / ".eda-run").write_text("")
    shutil.copy(task, home / "task.toml")
    inside = eda.Task.load(home / "task.toml").run(time_scale=0.05)
    with pytest.raises(eda.EdaError, match="which this run reads"):
        inside.save(tmp_path / "home")
    with pytest.raises(eda.EdaError, match="report 'all' is not none, figures or full"):
        run.save(tmp_path / "py", report="all")


def test_a_run_shows_its_summary_and_key_figures_in_a_notebook():
    run = eda.Task.load(REPO / "tasks/task3_draw_erase.toml").run(time_scale=0.05)
    html = run._repr_html_()
    assert html.startswith('<div class="eda-run"><style>.eda-run{')
    assert "<h3>task3-draw-erase</h3>" in html
    assert "checks pass" in html and "Metrics" not in html.split("<h3>")[0]
    # the drawing (the key figure) and the position's time course, not every figure
    assert html.count("<svg") == 2
    assert 'title="drawing.svg"' in html and 'title="position.svg"' in html


def test_pose_and_jacobian_in_one_call_equal_the_two_calls():
    m = eda.Model.iiwa14()
    for q in (Q, -0.5 * Q):
        T, J = m.frame_pose_and_jacobian(q, "flange")
        np.testing.assert_array_equal(T, m.frame_pose(q, "flange"))
        np.testing.assert_array_equal(J, m.frame_jacobian(q, "flange"))
    with pytest.raises(eda.EdaError, match="frame"):
        m.frame_pose_and_jacobian(Q, "nowhere")
