"""eda.Sim stepped from Python, and gains given as task files give them."""

import numpy as np
import pytest

import eda

# one phase: joint damping, a position element 1 cm from where the flange starts, an
# orientation element (the pen down, as in task 3); the simulated arm with friction and a
# table far below
Q0 = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0]
P0 = (eda.Model.iiwa14().frame_pose(Q0, "flange")[:3, 3] + [0.01, 0.0, 0.0]).tolist()
R0 = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
TASK = """
name = "stepped"
control_period_s = 0.001
velocity_filter_alpha = 0.5
[robot]
initial_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0]
[environment.sim]
viscous_friction = 0.5
coulomb_friction = 0.3
[environment.table]
height_m = -0.5
[[phases]]
name = "move"
duration_s = 0.8
joint_damping = [1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5]
[[phases.position]]
frame = "flange"
stiffness = [800.0, 800.0, 400.0]
damping = 80.0
trajectory = [{ type = "constant", position_m = [P0] }]
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = 5.0
matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
""".replace("[P0]", repr(P0))


def controller(task):
    c = eda.Controller(task.model)
    c.add_joint_damping([1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5])
    c.add_position("flange", [800.0, 800.0, 400.0], 80.0, p0=P0)
    c.add_orientation("flange", 50.0, 5.0, R0)
    return c


def stepped_q(sim, c, ticks):
    """The measured q of `ticks` ticks of a loop of read, Controller.step and Sim.step."""
    qs = []
    for _ in range(ticks):
        t, q, qd = sim.read()
        qs.append(q)
        sim.step(c.step(t, q, qd))
    return np.array(qs)


def test_a_python_loop_of_controller_and_sim_is_the_task_run():
    task = eda.Task.from_toml(TASK)
    run = task.run()
    sim, c = eda.Sim(task), controller(task)
    qs = []
    for _ in range(len(run.log["t_s"])):
        t, q, qd = sim.read()
        qs.append(q)
        state = sim.step(c.step(t, q, qd))
    qs = np.array(qs)
    logged = np.column_stack([run.log[f"q{i}_rad"] for i in range(1, 8)])
    assert qs.shape == logged.shape == (800, 7)
    np.testing.assert_allclose(qs, logged, rtol=0, atol=1e-12)
    assert state.t == pytest.approx(0.8)
    # the state is the arm's: its tool where the run's log has it at the next tick's read
    assert state.tool_position.shape == (3,) and np.all(state.contact_force == 0.0)
    # reset starts again where the simulator started: the same first steps
    sim.reset()
    t, q, qd = sim.read()
    assert t == 0.0 and np.array_equal(q, qs[0]) and np.all(qd == 0.0)


def test_a_bare_model_steps_and_faults_are_raised():
    m = eda.Model.iiwa14()
    sim = eda.Sim(m, q=[0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0], period_s=0.001)
    assert sim.dof == 7 and sim.period_s == 0.001
    # gravity is compensated: with no torque the arm stays (no friction, no table)
    for _ in range(100):
        sim.read()
        state = sim.step(np.zeros(7))
    np.testing.assert_allclose(state.q, [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0], atol=1e-9)
    # a torque that drives joint 1 to its velocity limit: the fault is named
    with pytest.raises(eda.EdaError, match="stopped"):
        for _ in range(5000):
            sim.read()
            sim.step([300.0, 0, 0, 0, 0, 0, 0])
    with pytest.raises(eda.EdaError, match="tau has 6 entries"):
        sim.step(np.zeros(6))
    with pytest.raises(eda.EdaError, match="outside its limits"):
        sim.reset(q=[0.0, 0.5, 0.0, 9.0, 0.0, 1.0, 0.0])
    with pytest.raises(eda.EdaError, match="NaN"):
        sim.step([float("nan")] * 7)


def test_gains_are_a_number_a_diagonal_or_a_matrix():
    m = eda.Model.iiwa14()
    q, qd = np.array([0.1, 0.5, -0.3, -1.2, 0.4, 0.8, -0.2]), np.full(7, 0.1)
    forms = [800.0, [800.0, 800.0, 800.0], np.eye(3) * 800.0, 800]
    taus = []
    for k in forms:
        c = eda.Controller(m)
        c.add_joint_damping(2.0)
        c.add_position("iiwa_link_7", k, [80.0, 80.0, 80.0], p0=[0.5, 0.0, 0.5])
        c.add_orientation("iiwa_link_7", 50, np.eye(3) * 5.0, np.eye(3))
        taus.append(c.step(0.0, q, qd))
    for tau in taus[1:]:
        np.testing.assert_array_equal(tau, taus[0])
    c = eda.Controller(m)
    with pytest.raises(TypeError, match="K: give a number"):
        c.add_position("iiwa_link_7", "stiff", 80.0, p0=[0.5, 0.0, 0.5])
    with pytest.raises(eda.EdaError, match="K has 2 entries, expected 3"):
        c.add_position("iiwa_link_7", [1.0, 2.0], 80.0, p0=[0.5, 0.0, 0.5])
    with pytest.raises(eda.EdaError, match="B has 6 entries, expected 7"):
        c.add_joint_damping([1.0] * 6)
    with pytest.raises(eda.EdaError, match="not finite"):
        c.add_joint_damping(float("inf"))


def test_a_run_offers_its_status_checks_record_and_named_arrays():
    text = TASK + """
[[checks]]
claim = "the flange stays near its target"
phase = "move"
metric = "tracking_rms_m"
max = 0.05
"""
    run = eda.Task.from_toml(text).run()
    assert run.status == "completed" and run.fault is None
    [check] = run.checks
    assert check["claim"] == "the flange stays near its target" and check["phase"] == "move"
    assert check["metric"] == "tracking_rms_m" and check["max"] == 0.05
    assert check["value"] == run.metrics["move"]["tracking_rms_m"] and check["passed"] is True
    assert run.record["outcome"]["status"] == "completed"
    assert run.record["phases"][0]["name"] == "move"
    n = len(run.log["t_s"])
    assert run.t.shape == (n,) and run.q.shape == run.qd.shape == run.tau.shape == (n, 7)
    assert run.p.shape == run.p0.shape == (n, 3)
    np.testing.assert_array_equal(run.q[:, 3], run.log["q4_rad"])
    np.testing.assert_array_equal(run.p[:, 2], run.log["p_z_m"])
    np.testing.assert_array_equal(run.t, run.log["t_s"])


def test_load_refuses_what_check_static_refuses():
    # the virtual position 10 cm from where the flange starts, no approach: refused at the
    # first phase's start, which load now simulates (as `eda check --static`)
    far = TASK.replace(repr(P0), repr([P0[0] + 0.1, P0[1], P0[2]]))
    far = far.replace("[robot]", '[robot]\napproach = "refuse"')
    with pytest.raises(eda.EdaError, match="max_start_jump_m"):
        eda.Task.from_toml(far)


TERMS = [
    {"type": "constant", "position_m": P0},
    {"type": "submovement", "amplitude_m": [0.0, 0.04, -0.02], "start_s": 0.1, "duration_s": 0.4},
    {"type": "oscillation", "plane": "xy", "radius_m": 0.01, "omega_rad_s": 6.0, "ramp_s": 0.2},
]
TERMS_TOML = (
    "[{ type = \"constant\", position_m = " + repr(P0) + " }, "
    "{ type = \"submovement\", amplitude_m = [0.0, 0.04, -0.02], start_s = 0.1, duration_s = 0.4 }, "
    "{ type = \"oscillation\", plane = \"xy\", radius_m = 0.01, omega_rad_s = 6.0, ramp_s = 0.2 }]"
)


def test_trajectory_terms_from_python_are_the_task_files():
    # the same terms in the task file, as dicts and as TOML text: the same run to 1e-12
    text = TASK.replace("trajectory = [{ type = \"constant\", position_m = " + repr(P0) + " }]",
                        "trajectory = " + TERMS_TOML)
    assert text != TASK
    task = eda.Task.from_toml(text)
    logged = np.column_stack([task.run().log[f"q{i}_rad"] for i in range(1, 8)])
    for terms in (TERMS, TERMS_TOML):
        sim, c = eda.Sim(task), eda.Controller(task.model)
        c.add_joint_damping([1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5])
        c.add_position("flange", [800.0, 800.0, 400.0], 80.0, trajectory=terms)
        c.add_orientation("flange", 50.0, 5.0, R0)
        np.testing.assert_allclose(stepped_q(sim, c, len(logged)), logged, rtol=0, atol=1e-12)
    # errors name the argument and the term, as a task file's name the key
    c = eda.Controller(task.model)
    with pytest.raises(eda.EdaError, match="unknown field `radius`"):
        c.add_position("flange", 800.0, 80.0, trajectory=[{"type": "oscillation", "radius": 0.01}])
    with pytest.raises(eda.EdaError, match="no term places"):
        c.add_position("flange", 800.0, 80.0, trajectory=TERMS[2:])
    with pytest.raises(eda.EdaError, match=r"trajectory\[1\].duration_s: 1e300 is outside"):
        c.add_position("flange", 800.0, 80.0, trajectory=[TERMS[0], dict(TERMS[1], duration_s=1e300)])
    with pytest.raises(eda.EdaError, match="give one of"):
        c.add_position("flange", 800.0, 80.0, p0=P0, trajectory=TERMS)


TURN = {"to_rpy_rad": [0.15, 3.0, 0.1], "start_s": 0.1, "duration_s": 0.5}
MOVES = [{"start_s": 0.05, "duration_s": 0.4, "amplitude_rad": [0.0, 0.0, 0.1, 0.0, -0.1, 0.0, 0.05]},
         {"start_s": 0.5, "duration_s": 0.3, "to_rad": [0.0, 0.6, 0.05, -1.4, -0.05, 1.14, 0.1]}]


def test_a_turn_and_joint_moves_from_python_are_the_task_files():
    # the task file's orientation turn and joint-impedance moves, given to add_orientation and
    # add_joint_impedance as dicts and as TOML text: the same run to 1e-12
    text = TASK.replace('matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]',
                        'matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]\n'
                        'turn = { to_rpy_rad = [0.15, 3.0, 0.1], start_s = 0.1, duration_s = 0.5 }\n'
                        '[[phases.joint_impedance]]\nstiffness = 20.0\ndamping = 2.0\nmoves = ['
                        '{ start_s = 0.05, duration_s = 0.4, amplitude_rad = [0.0, 0.0, 0.1, 0.0, -0.1, 0.0, 0.05] }, '
                        '{ start_s = 0.5, duration_s = 0.3, to_rad = [0.0, 0.6, 0.05, -1.4, -0.05, 1.14, 0.1] }]')
    assert "turn" in text and "joint_impedance" in text
    task = eda.Task.from_toml(text)
    run = task.run()
    assert run.status == "completed", run.fault
    # the joint reference is logged: its last tick (1 ms before the move ends) at the goal
    assert run.q0.shape == run.q.shape
    np.testing.assert_allclose(run.q0[-1], MOVES[1]["to_rad"], rtol=0, atol=1e-6)
    assert run.metrics["move"]["joint_tracking_rms_rad"] > 0
    logged = np.column_stack([run.log[f"q{i}_rad"] for i in range(1, 8)])
    turn_toml = "{ to_rpy_rad = [0.15, 3.0, 0.1], start_s = 0.1, duration_s = 0.5 }"
    moves_toml = text.split("moves = ")[1].split("\n")[0]
    for turn, moves in ((TURN, MOVES), (turn_toml, moves_toml)):
        sim, c = eda.Sim(task), eda.Controller(task.model)
        c.add_joint_damping([1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5])
        c.add_position("flange", [800.0, 800.0, 400.0], 80.0, p0=P0)
        c.add_orientation("flange", 50.0, 5.0, R0, turn=turn)
        c.add_joint_impedance(20.0, 2.0, sim.read()[1], moves=moves)
        np.testing.assert_allclose(stepped_q(sim, c, len(logged)), logged, rtol=0, atol=1e-12)
    # the turn and the moves moved the arm: not the run without them
    plain = np.column_stack([eda.Task.from_toml(TASK).run().log[f"q{i}_rad"] for i in range(1, 8)])
    assert np.abs(plain - logged).max() > 0.01
    # errors name the argument and the key, as a task file's name the key
    c = eda.Controller(task.model)
    with pytest.raises(eda.EdaError, match=r"turn.duration_s: 1e300 is outside"):
        c.add_orientation("flange", 50.0, 5.0, R0, turn=dict(TURN, duration_s=1e300))
    with pytest.raises(eda.EdaError, match="turn: unknown field `to_rpy`"):
        c.add_orientation("flange", 50.0, 5.0, R0, turn={"to_rpy": [0, 0, 0], "start_s": 0, "duration_s": 1})
    with pytest.raises(eda.EdaError, match="give the goal"):
        c.add_orientation("flange", 50.0, 5.0, R0, turn={"start_s": 0.0, "duration_s": 1.0})
    with pytest.raises(eda.EdaError, match=r"moves\[1\].to_rad: joint 4 at -3"):
        c.add_joint_impedance(20.0, 2.0, Q0, moves=[MOVES[0], dict(MOVES[1], to_rad=[0, 0, 0, -3.0, 0, 0, 0])])
    with pytest.raises(eda.EdaError, match=r"moves\[0\].amplitude_rad.*outside its limits"):
        c.add_joint_impedance(20.0, 2.0, Q0, moves=[dict(MOVES[0], amplitude_rad=[0, 0, 0, 0, 0, 0, 4.0])])
    with pytest.raises(eda.EdaError, match=r"moves\[0\].amplitude_rad: has 3 entries, expected 7"):
        c.add_joint_impedance(20.0, 2.0, Q0, moves=[dict(MOVES[0], amplitude_rad=[0, 0, 0])])
    with pytest.raises(eda.EdaError, match="q0: joint 2 at 3"):
        c.add_joint_impedance(20.0, 2.0, [0, 3.0, 0, 0, 0, 0, 0])
    with pytest.raises(TypeError, match="moves: give a list of dicts or TOML text"):
        c.add_joint_impedance(20.0, 2.0, Q0, moves=[object()])


# a pen on the table draws a 6 cm line, then an eraser sweeps back over it; the pen tip
# starts 2 mm above the table and its virtual position runs 1 cm below it
DRAW = """
name = "line"
control_period_s = 0.001
[robot]
initial_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0]
[[robot.tools]]
name = "pen"
parent = "flange"
offset_m = [0.0, 0.0, 0.2]
contact = { kind = "pen" }
[[robot.tools]]
name = "eraser"
parent = "flange"
offset_m = [0.005, 0.0, 0.2]
contact = { kind = "eraser", length_m = 0.06, width_m = 0.04, points_x = 5, points_y = 3 }
[environment.table]
height_m = 0.212
[environment.canvas]
origin_m = [0.45, -0.1]
size_m = [0.3, 0.2]
resolution_m = 0.001
[[phases]]
name = "draw"
duration_s = 0.8
tool = "pen"
joint_damping = 1.0
max_start_jump_m = 0.04
[[phases.position]]
frame = "pen"
stiffness = 600.0
damping = 60.0
trajectory = [{ type = "constant", position_m = [0.6, 0.0, 0.202] },
              { type = "submovement", amplitude_m = [-0.06, 0.0, 0.0], start_s = 0.1, duration_s = 0.6 }]
[[phases.orientation]]
frame = "pen"
stiffness = 50.0
damping = 5.0
matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
[[phases]]
name = "erase"
duration_s = 0.8
tool = "eraser"
joint_damping = 1.0
max_start_jump_m = 0.04
[[phases.position]]
frame = "eraser"
stiffness = 600.0
damping = 60.0
trajectory = [{ type = "constant", position_m = [0.54, 0.0, 0.202] },
              { type = "submovement", amplitude_m = [0.06, 0.0, 0.0], start_s = 0.1, duration_s = 0.6 }]
[[phases.orientation]]
frame = "eraser"
stiffness = 50.0
damping = 5.0
matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
"""


def phase_controller(task, frame, terms):
    c = eda.Controller(task.model)
    c.add_joint_damping(1.0)
    c.add_position(frame, 600.0, 60.0, trajectory=terms)
    c.add_orientation(frame, 50.0, 5.0, R0)
    return c


def test_a_stepped_pen_inks_the_canvas_as_the_task_run_and_an_eraser_erases_it():
    task = eda.Task.from_toml(DRAW)
    run = task.run()
    assert run.status == "completed", run.fault
    rows = 800  # the draw phase's ticks
    logged = np.column_stack([run.log[f"q{i}_rad"] for i in range(1, 8)])[:rows]
    ink_after_draw = np.array(run.record["ink_after_phase"][0])
    assert len(ink_after_draw) > 40  # a line of cells of 1 mm
    sim = eda.Sim(task)
    assert sim.ink.shape == (0, 2)
    c = phase_controller(task, "pen", [{"type": "constant", "position_m": [0.6, 0.0, 0.202]},
                                       {"type": "submovement", "amplitude_m": [-0.06, 0.0, 0.0], "start_s": 0.1, "duration_s": 0.6}])
    qs = []
    for _ in range(rows):
        t, q, qd = sim.read()
        qs.append(q)
        state = sim.step(c.step(t, q, qd))
    np.testing.assert_allclose(np.array(qs), logged, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(sim.ink, ink_after_draw)
    assert state.contact_force[2] > 1.0
    # the eraser mounted: the state reports its frame, 5 mm along the flange's x from the pen
    pen = state.tool_position
    sim.mount("erase")
    eraser = task.model.frame_pose(sim.state.q, "eraser")[:3, 3]
    np.testing.assert_allclose(sim.state.tool_position, eraser, rtol=0, atol=1e-12)
    assert np.linalg.norm(eraser - pen) == pytest.approx(0.005, abs=1e-9)
    c = phase_controller(task, "eraser", [{"type": "constant", "position_m": [0.54, 0.0, 0.202]},
                                          {"type": "submovement", "amplitude_m": [0.06, 0.0, 0.0], "start_s": 0.1, "duration_s": 0.6}])
    t0 = sim.read()[0]
    for _ in range(rows):
        t, q, qd = sim.read()
        sim.step(c.step(t - t0, q, qd))
    left = len(sim.ink)
    assert left < len(ink_after_draw) / 4, (left, len(ink_after_draw))
    # reset: a blank canvas and the pen again
    sim.reset()
    assert sim.ink.shape == (0, 2)
    np.testing.assert_array_equal(sim.state.tool_position, eda.Sim(task).state.tool_position)
    with pytest.raises(eda.EdaError, match=r"no phase 'wipe' \(its phases: 'draw', 'erase'\)"):
        sim.mount("wipe")
    with pytest.raises(eda.EdaError, match="phase 2 is not one of the task's 2 phases"):
        sim.mount(2)
    with pytest.raises(TypeError, match="a phase's name"):
        sim.mount(1.5)
    with pytest.raises(eda.EdaError, match="bare model has no tools"):
        eda.Sim(task.model).mount(0)
    assert eda.Sim(task.model).ink is None
