"""The belt model's compiled pass (robot/belt/kernel.py): what it computes, bit for bit, and how it
handles PyBullet's objects. The physics it computes is judged by the test_physics_* modules."""

from __future__ import annotations

import gc
import hashlib
import subprocess
import sys
import tracemalloc

import numpy as np
import pybullet
import pytest

from crawler_gym.robot.belt import BeltParams
from crawler_gym.robot.belt import model as belt_model
from crawler_gym.sim import Simulation
from crawler_gym.sim.scenarios import CONTROL_DT_S, StepClimbSchedule, step_boxes
from tests.paths import REPO_ROOT, with_repo_on_path


def trajectory_digest(control_steps: int = 40) -> str:
    """A hash of the robot's poses over drives that take the pass down every branch: a 0.30 m step
    climbed while turning (box edges, pulled-in run contacts, sticking and sliding), a weak motor
    accelerating on flat ground (the motor-limit scaling), then braking (a braked side), and braked
    standing on its lowered flippers (the elements scaled for the yaw mode)."""
    digest = hashlib.sha256()
    with Simulation(belt=BeltParams(max_force_n=60.0)) as sim:
        n = round(CONTROL_DT_S / sim.physics_dt_s)

        def record() -> None:
            state = sim.robot_state()
            digest.update(np.asarray(state.position_m).tobytes() + np.asarray(state.quaternion_xyzw).tobytes())

        sim.load_terrain(step_boxes(0.30, start_x_m=0.45))
        schedule = StepClimbSchedule(0.45, 0.30)
        sim.reset_robot((0.0, 0.0, None), 0.0, schedule.initial())
        sim.set_drive(0.3, 0.1)
        for _ in range(control_steps):
            state = sim.robot_state()
            sim.set_flipper_targets(schedule(state.position_m, state.pitch_rad))
            sim.step(n)
            record()
        sim.load_terrain(np.zeros((0, 10)))
        sim.reset_robot((0.0, 0.0, None), 0.0, (0.0, 0.0, 0.0, 0.0))
        for drive in ((0.6, 0.0), (0.0, 0.0)):
            sim.set_drive(*drive)
            for _ in range(control_steps // 2):
                sim.step(n)
                record()
        sim.reset_robot((0.0, 0.0, None), 0.0, (-0.3, -0.3, -0.3, -0.3))
        for _ in range(control_steps // 2):
            sim.step(n)
            record()
    return digest.hexdigest()


def test_the_compiled_pass_computes_its_python_source_bit_for_bit() -> None:
    # NUMBA_DISABLE_JIT runs kernel.py as plain Python (its C-API calls through ctypes): the same
    # trajectory to the last bit shows that compiling kept every operation and its order.
    code = "from tests.robot.test_belt_kernel import trajectory_digest; print(trajectory_digest())"
    env = with_repo_on_path() | {"NUMBA_DISABLE_JIT": "1"}
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split()[-1] == trajectory_digest()


def test_the_arrays_grow_and_keep_the_deflections(monkeypatch: pytest.MonkeyPatch) -> None:
    reference = trajectory_digest(20)
    # room for one contact: the arrays grow at the first contacts and again when more come
    monkeypatch.setattr(belt_model, "_START_CAPACITY", 1)
    assert trajectory_digest(20) == reference


def test_a_failed_pybullet_call_raises_pybullets_error() -> None:
    sim = Simulation()
    sim.step(1)
    belt = sim._belt
    pybullet.disconnect(sim._cid)
    with pytest.raises(pybullet.error, match="Not connected"):
        belt.apply()


def test_the_pass_keeps_no_python_object() -> None:
    # the pass creates and frees Python objects (argument tuples, floats) on every substep and
    # borrows the model's: after thousands of substeps none is left over, nor a reference
    with Simulation() as sim:
        sim.load_terrain(step_boxes(0.30, start_x_m=0.45))
        sim.reset_robot((0.0, 0.0, None), 0.0, (0.0, 0.0, 0.0, 0.0))
        sim.set_drive(0.3, 0.1)
        sim.step(200)
        belt = sim._belt
        # (the small ints passed, robot, frame and client, are shared by all code: their counts vary)
        borrowed = [belt._contacts_args, *belt._state_args, pybullet.getContactPoints, pybullet.applyExternalForce]
        gc.collect()  # first: the garbage of earlier tests holds references too
        counts = [sys.getrefcount(obj) for obj in borrowed]
        tracked = len(gc.get_objects())
        tracemalloc.start()
        sim.step(100)
        before = tracemalloc.get_traced_memory()[0]
        sim.step(3000)
        grown = tracemalloc.get_traced_memory()[0] - before
        tracemalloc.stop()
        gc.collect()
        # a leak of one float a contact would be 7 * 3000 * 24 bytes = 0.5 MB
        assert grown < 20_000, f"{grown} bytes kept over 3000 substeps"
        assert [sys.getrefcount(obj) for obj in borrowed] == counts
        assert len(gc.get_objects()) - tracked < 50
