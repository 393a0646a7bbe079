"""The compiled flipper-angle search gives the angles of the plain NumPy search it replaced."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import crawler_gym  # noqa: F401  (registers the ids)
from crawler_gym.contract import PROPRIO
from crawler_gym.control import GeometricController, make_policy
from crawler_gym.control.base import as_batch


def _numpy_search(
    controller: GeometricController, h_f: np.ndarray, frames: np.ndarray, clamp: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Every point of every candidate at once, then the largest touching candidate (the search before the kernel)."""
    n, count = frames.shape[0], controller.angles_rad.size
    basis = np.stack([np.ones(controller._s_cos.size), controller._s_cos.ravel(), controller._s_sin.ravel()])
    points = frames @ basis  # (n, 3, 4, S * A)
    u, v, z = points[:, 0], points[:, 1], points[:, 2]
    rows, width = h_f.shape[1:]
    if clamp:
        u, v = np.clip(u, 0.0, rows - 1.0 - 1e-9), np.clip(v, 0.0, width - 1.0 - 1e-9)
    r, q = u.astype(np.intp), v.astype(np.intp)
    fu, fv = u - r, v - q
    layer = np.broadcast_to(h_f, (n, rows, width))[np.arange(n)[:, None, None], r, q]
    h01 = np.broadcast_to(h_f, (n, rows, width))[np.arange(n)[:, None, None], r, q + 1]
    h10 = np.broadcast_to(h_f, (n, rows, width))[np.arange(n)[:, None, None], r + 1, q]
    h11 = np.broadcast_to(h_f, (n, rows, width))[np.arange(n)[:, None, None], r + 1, q + 1]
    near = layer + (h01 - layer) * fv
    far = h10 + (h11 - h10) * fv
    clearance = (z - (near + (far - near) * fu)).reshape(n, 4, -1, count).min(axis=2)
    touching = clearance <= controller.contact_tol_m
    top = np.where(touching, np.arange(count), -1).max(axis=-1)
    found = top >= 0
    top = np.maximum(top, 0)
    nxt = np.minimum(top + 1, count - 1)
    m0 = np.take_along_axis(clearance, top[..., None], -1)[..., 0]
    m1 = np.take_along_axis(clearance, nxt[..., None], -1)[..., 0]
    frac = np.minimum(np.maximum(-m0 / np.maximum(m1 - m0, 1e-12), 0.0), 1.0)
    angles = controller.angles_rad[top] + frac * (controller.angles_rad[nxt] - controller.angles_rad[top])
    return np.where(found, angles, controller.spec.flipper_min_rad), found


def _climb_observations(env_id: str, steps: int = 120) -> tuple[gym.Env, list]:
    env = gym.make(env_id)
    policy = make_policy("geometric", env)
    level_map = env.unwrapped.level_map()
    obs, _ = env.reset(seed=4)
    seen = []
    for _ in range(steps):
        seen.append((obs, level_map.map_view()))
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            obs, _ = env.reset()
    return env, seen


def test_the_kernel_gives_the_numpy_searchs_angles_on_patches_and_on_a_level():
    controller = GeometricController()
    captured = {}
    search = controller._flipper_angles

    def spy(h_f, frames, clamp=False):
        captured["args"] = (h_f, frames, clamp)
        return search(h_f, frames, clamp)

    controller._flipper_angles = spy
    worst, compared = 0.0, 0
    for env_id in ("CrawlerStep-v0", "CrawlerStairs-v0", "CrawlerCorridor-v0"):
        env, seen = _climb_observations(env_id)
        for obs, (elevation, position, yaw) in seen[::4]:
            proprio, _, _ = as_batch(obs)
            command, roll, pitch = (
                proprio[0, PROPRIO["command"]],
                proprio[0, PROPRIO["roll"]][0],
                proprio[0, PROPRIO["pitch"]][0],
            )
            for source in ("patch", "level"):
                if source == "patch":
                    controller.plan(obs)
                else:
                    controller.plan_on_level(elevation, position, yaw, command, roll, pitch)
                h_f, frames, clamp = captured["args"]
                angles, found = search(h_f, frames, clamp)
                expected, expected_found = _numpy_search(controller, h_f, frames, clamp)
                np.testing.assert_array_equal(found, expected_found)
                worst = max(worst, float(np.abs(angles - expected).max()))
                compared += 1
        env.close()
    assert compared >= 90
    assert worst < 1e-9  # the same candidates touch; only the points' last bits may differ (BLAS's sums)


def test_a_batch_of_observations_gives_each_its_own_angles():
    env, seen = _climb_observations("CrawlerStairs-v0", steps=120)
    env.close()
    controller = GeometricController()
    observations = [obs for obs, _ in seen[::15]]
    batch = {k: np.stack([o[k] for o in observations]) for k in observations[0]}
    together = controller.plan(batch).flipper_angles_rad
    one_by_one = np.stack([controller.plan(o).flipper_angles_rad for o in observations])
    np.testing.assert_allclose(together, one_by_one, atol=1e-12)
    assert np.ptp(together, axis=0).max() > 0.1  # the observations differ (stairs ahead): the check means something
