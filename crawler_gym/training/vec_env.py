"""Several envs a worker process, their observations in shared memory: :class:`SharedMemoryVecEnv`.

SB3's ``SubprocVecEnv`` runs one env a process and pickles every observation through a pipe: a
vector step wakes every worker and the training process once per env. On this project's 2-core
machine two such workers stepped CrawlerMixed-v0 slower than one process alone (docs/training.md,
"Throughput"): each step paid a process wake-up, and a training with 2 envs paid SB3's per-step Python
and the policy's forward for every 2 env steps. Here each worker steps its share of the envs in one
go, writes observations, rewards and dones straight into arrays shared with the training process,
and sends back only the step's ``info`` dicts.

Same semantics as ``DummyVecEnv``: env ``i`` is reset with ``seed + i`` after :meth:`seed`, a done env
is reset at once and its last observation is ``info["terminal_observation"]``, ``TimeLimit.truncated``
is set, rewards are float32. So the same seeds give the same observations and rewards as
``DummyVecEnv`` (tests/training/test_vec_env.py).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import traceback
from collections.abc import Callable, Sequence
from multiprocessing import resource_tracker, shared_memory
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnv, VecEnvIndices

# (key, shape, dtype) of each observation array; key None for a non-Dict space
ArraySpec = tuple[str | None, tuple[int, ...], str]


def usable_cores() -> int:
    """The cores this process may run on (its affinity where the platform has it)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform
        return os.cpu_count() or 1


def split_envs(n_envs: int, n_workers: int) -> list[range]:
    """Env indices of each worker: contiguous, as even as can be (16 over 3: 6, 5, 5)."""
    if not 1 <= n_workers <= n_envs:
        raise ValueError(f"n_workers={n_workers} must be between 1 and n_envs={n_envs}")
    sizes = [n_envs // n_workers + (w < n_envs % n_workers) for w in range(n_workers)]
    starts = np.cumsum([0, *sizes]).tolist()
    return [range(a, b) for a, b in zip(starts[:-1], starts[1:])]


def _array_specs(space: spaces.Space) -> list[ArraySpec]:
    if isinstance(space, spaces.Dict):
        return [(key, *_box_like(sub, key)) for key, sub in space.spaces.items()]
    return [(None, *_box_like(space, None))]


def _box_like(space: spaces.Space, key: str | None) -> tuple[tuple[int, ...], str]:
    if not isinstance(space, (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)):
        where = f"observation key {key!r}" if key else "the observation"
        raise TypeError(
            f"SharedMemoryVecEnv: {where} is a {type(space).__name__}; it takes Box-like spaces or a Dict of them"
        )
    return tuple(space.shape), np.dtype(space.dtype).str


class _SharedArrays:
    """Named shared-memory blocks, each viewed as a numpy array of ``(n_envs, *shape)``."""

    def __init__(self, specs: Sequence[tuple[str, tuple[int, ...], str]], names: Sequence[str] | None = None) -> None:
        self.owner = names is None
        self.blocks: list[shared_memory.SharedMemory] = []
        self.arrays: dict[str, np.ndarray] = {}
        for i, (label, shape, dtype) in enumerate(specs):
            size = max(int(np.prod(shape)) * np.dtype(dtype).itemsize, 1)
            block = shared_memory.SharedMemory(create=True, size=size) if names is None else _attach(names[i])
            self.blocks.append(block)
            self.arrays[label] = np.ndarray(shape, dtype=dtype, buffer=block.buf)

    @property
    def names(self) -> list[str]:
        return [block.name for block in self.blocks]

    def close(self) -> None:
        self.arrays.clear()  # the views first: a block with live views cannot close
        for block in self.blocks:
            block.close()
            if self.owner:
                block.unlink()
        self.blocks.clear()


def _attach(name: str) -> shared_memory.SharedMemory:
    """A block that the training process made and alone unlinks. Python < 3.13 registers it with the
    resource tracker again on attaching; the workers share the training process's tracker
    (:class:`SharedMemoryVecEnv` starts it before them), which keeps a set of names, so that is harmless."""
    return shared_memory.SharedMemory(name=name)


def _buffer_specs(
    n_envs: int, obs_specs: list[ArraySpec], action_space: spaces.Space
) -> list[tuple[str, tuple[int, ...], str]]:
    specs = [(f"obs:{key}", (n_envs, *shape), dtype) for key, shape, dtype in obs_specs]
    specs.append(("actions", (n_envs, *action_space.shape), np.dtype(action_space.dtype).str))
    specs.append(("rewards", (n_envs,), np.dtype(np.float32).str))
    specs.append(("dones", (n_envs,), np.dtype(bool).str))
    return specs


def _worker(conn: Any, env_fns: CloudpickleWrapper, first: int) -> None:
    """One worker: make its envs, report their spaces, attach the shared arrays, then serve commands.

    Every reply is ``("ok", payload)`` or ``("error", traceback text)``; an error leaves the worker
    serving, so that the training process can close it.
    """
    from stable_baselines3.common.env_util import is_wrapped
    from stable_baselines3.common.vec_env.patch_gym import _patch_env

    envs: list[gym.Env] = []
    shared: _SharedArrays | None = None
    try:
        envs = [_patch_env(fn()) for fn in env_fns.var]
        conn.send(("ok", (envs[0].observation_space, envs[0].action_space)))
    except Exception:
        conn.send(("error", traceback.format_exc()))
    local = range(first, first + len(envs))
    while True:
        try:
            cmd, data = conn.recv()
        except (EOFError, KeyboardInterrupt):
            break
        try:
            if cmd == "step":
                assert shared is not None
                payload: Any = _step(envs, local, shared.arrays)
            elif cmd == "attach":
                specs, names = data
                shared = _SharedArrays(specs, names)
                payload = None
            elif cmd == "reset":
                assert shared is not None
                reset_infos = []
                for env, i, (seed, options) in zip(envs, local, data):
                    obs, reset_info = env.reset(seed=seed, **({"options": options} if options else {}))
                    _write_obs(shared.arrays, i, obs)
                    reset_infos.append(reset_info)
                payload = reset_infos
            elif cmd == "get_attr":
                name, which = data
                payload = [envs[j].get_wrapper_attr(name) for j in which]
            elif cmd == "has_attr":
                payload = all(_has_attr(env, data) for env in envs)
            elif cmd == "set_attr":
                name, value, which = data
                for j in which:
                    setattr(envs[j], name, value)
                payload = None
            elif cmd == "env_method":
                name, args, kwargs, which = data
                payload = [envs[j].get_wrapper_attr(name)(*args, **kwargs) for j in which]
            elif cmd == "is_wrapped":
                wrapper, which = data
                payload = [is_wrapped(envs[j], wrapper) for j in which]
            elif cmd == "render":
                payload = [env.render() for env in envs]
            elif cmd == "close":
                for env in envs:
                    env.close()
                if shared is not None:
                    shared.close()
                conn.send(("ok", None))
                break
            else:
                raise ValueError(f"unknown command {cmd!r}")
            conn.send(("ok", payload))
        except AttributeError:  # the caller may expect it (SB3 asks every env for ``render_mode``)
            conn.send(("attribute_error", traceback.format_exc()))
        except Exception:
            conn.send(("error", traceback.format_exc()))
    conn.close()


def _has_attr(env: gym.Env, name: str) -> bool:
    try:
        env.get_wrapper_attr(name)
    except AttributeError:
        return False
    return True


def _write_obs(arrays: dict[str, np.ndarray], i: int, obs: Any) -> None:
    if isinstance(obs, dict):
        for key, value in obs.items():
            arrays[f"obs:{key}"][i] = value
    else:
        arrays["obs:None"][i] = obs


def _step(envs: list[gym.Env], local: range, arrays: dict[str, np.ndarray]) -> tuple[list[dict], dict[int, dict]]:
    """Step each env with its action from the shared array, as DummyVecEnv does (reset when done);
    the infos, and the reset infos of the envs that were reset, by env index."""
    infos, reset_infos = [], {}
    actions, rewards, dones = arrays["actions"], arrays["rewards"], arrays["dones"]
    for env, i in zip(envs, local):
        # a copy: an env may keep its action (the flipper jerk term does), and the array is rewritten next step
        obs, reward, terminated, truncated, info = env.step(np.array(actions[i]))
        done = terminated or truncated
        info["TimeLimit.truncated"] = truncated and not terminated
        if done:
            info["terminal_observation"] = obs
            obs, reset_infos[i] = env.reset()
        _write_obs(arrays, i, obs)
        rewards[i], dones[i] = reward, done
        infos.append(info)
    return infos, reset_infos


class WorkerError(RuntimeError):
    """A worker process raised (its traceback is in the message) or died."""


class SharedMemoryVecEnv(VecEnv):
    """``len(env_fns)`` envs over ``n_workers`` processes (default: the usable cores, at most one an
    env), each stepping its contiguous share in turn; observations, actions, rewards and dones in
    shared memory.

    ``start_method``: ``spawn`` (default, as ``crawler-gym train`` always used: the workers import
    what they need afresh, nothing of torch's state is copied), ``forkserver`` or ``fork``.
    """

    def __init__(
        self, env_fns: list[Callable[[], gym.Env]], n_workers: int | None = None, start_method: str = "spawn"
    ) -> None:
        n_envs = len(env_fns)
        if n_envs < 1:
            raise ValueError("SharedMemoryVecEnv needs at least one env")
        n_workers = min(usable_cores(), n_envs) if n_workers is None else n_workers
        self.slices = split_envs(n_envs, n_workers)
        self.waiting = False
        self.closed = False
        self._shared: _SharedArrays | None = None
        ctx = mp.get_context(start_method)
        resource_tracker.ensure_running()  # before the workers, so that they share it (see _attach)
        self.remotes, self.processes = [], []
        for share in self.slices:
            remote, work_remote = ctx.Pipe()
            fns = CloudpickleWrapper([env_fns[i] for i in share])
            # daemon: a crashed training process takes its workers with it
            process = ctx.Process(target=_worker, args=(work_remote, fns, share.start), daemon=True)
            process.start()
            work_remote.close()
            self.remotes.append(remote)
            self.processes.append(process)
        try:
            spaces_of = self._gather(range(n_workers), "starting")  # each worker's envs made, side by side
            observation_space, action_space = spaces_of[0]
            obs_specs = _array_specs(observation_space)
            specs = _buffer_specs(n_envs, obs_specs, action_space)
            self._shared = _SharedArrays(specs)
            self._send_all("attach", (specs, self._shared.names))
            self._gather(range(n_workers), "attach")
        except BaseException:
            self.close()
            raise
        self._obs_keys = [key for key, _, _ in obs_specs]
        super().__init__(n_envs, observation_space, action_space)

    # --- the pipe protocol -------------------------------------------------------------------
    def _send(self, w: int, cmd: str, data: Any = None) -> None:
        try:
            self.remotes[w].send((cmd, data))
        except OSError:  # a dead worker: its reply's EOF, in _gather, says so
            pass

    def _send_all(self, cmd: str, data: Any = None) -> None:
        for w in range(len(self.remotes)):
            self._send(w, cmd, data)

    def _gather(self, workers: Sequence[int], cmd: str) -> list[Any]:
        """Every worker's reply, in order; all are read before raising, so the pipes stay in step."""
        replies, errors, attribute_errors = [], [], 0
        for w in workers:
            try:
                status, payload = self.remotes[w].recv()
            except (EOFError, ConnectionError, OSError):
                process = self.processes[w]
                process.join(timeout=1.0)
                status = "error"
                payload = f"the worker process (pid {process.pid}) died, exit code {process.exitcode}"
            if status == "attribute_error":
                attribute_errors += 1
                errors.append(f"worker {w}: {payload}")
            elif status == "error":
                errors.append(
                    f"worker {w} (envs {self.slices[w].start}-{self.slices[w].stop - 1}) failed in {cmd!r}:\n{payload}"
                )
            replies.append(payload)
        if errors:
            raise (AttributeError if attribute_errors == len(errors) else WorkerError)("\n".join(errors))
        return replies

    def _workers_of(self, indices: VecEnvIndices) -> dict[int, list[int]]:
        """Each worker holding some of ``indices``, with their positions in its share."""
        chosen: dict[int, list[int]] = {}
        for i in self._get_indices(indices):
            w = next(w for w, share in enumerate(self.slices) if i in share)
            chosen.setdefault(w, []).append(i - self.slices[w].start)
        return chosen

    def _per_env(self, cmd: str, make_data: Callable[[list[int]], Any], indices: VecEnvIndices) -> list[Any]:
        chosen = self._workers_of(indices)
        for w, which in chosen.items():
            self._send(w, cmd, make_data(which))
        return [value for payload in self._gather(list(chosen), cmd) for value in payload]

    # --- VecEnv --------------------------------------------------------------------------------
    def _observations(self) -> Any:
        assert self._shared is not None
        arrays = self._shared.arrays
        if self._obs_keys == [None]:
            return arrays["obs:None"].copy()
        # copies: VecNormalize keeps the raw observation, and the workers rewrite the arrays next step
        return {key: arrays[f"obs:{key}"].copy() for key in self._obs_keys}

    def reset(self) -> Any:
        for w, share in enumerate(self.slices):
            self._send(w, "reset", [(self._seeds[i], self._options[i]) for i in share])
        self.reset_infos = [info for infos in self._gather(range(len(self.slices)), "reset") for info in infos]
        self._reset_seeds()
        self._reset_options()
        return self._observations()

    def step_async(self, actions: np.ndarray) -> None:
        assert self._shared is not None
        self._shared.arrays["actions"][:] = actions
        self._send_all("step")
        self.waiting = True

    def step_wait(self) -> Any:
        assert self._shared is not None
        try:
            replies = self._gather(range(len(self.slices)), "step")
        finally:
            self.waiting = False
        infos = [info for worker_infos, _ in replies for info in worker_infos]
        for _, reset_infos in replies:  # as in DummyVecEnv, an env's reset info stays until its next reset
            for i, reset_info in reset_infos.items():
                self.reset_infos[i] = reset_info
        arrays = self._shared.arrays
        return self._observations(), arrays["rewards"].copy(), arrays["dones"].copy(), infos

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        for remote, process in zip(self.remotes, self.processes):
            if process.is_alive():
                try:
                    if self.waiting:
                        remote.recv()
                    remote.send(("close", None))
                    remote.recv()
                except (EOFError, ConnectionError, OSError):
                    pass
            process.join(timeout=10.0)
            if process.is_alive():  # a worker stuck in an env's code
                process.terminate()
                process.join()
            remote.close()
        if self._shared is not None:
            self._shared.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        self._send_all("render")
        return [image for images in self._gather(range(len(self.slices)), "render") for image in images]

    def has_attr(self, attr_name: str) -> bool:
        self._send_all("has_attr", attr_name)
        return all(self._gather(range(len(self.slices)), "has_attr"))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._per_env("get_attr", lambda which: (attr_name, which), indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        chosen = self._workers_of(indices)
        for w, which in chosen.items():
            self._send(w, "set_attr", (attr_name, value, which))
        self._gather(list(chosen), "set_attr")

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        return self._per_env("env_method", lambda which: (method_name, method_args, method_kwargs, which), indices)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return self._per_env("is_wrapped", lambda which: (wrapper_class, which), indices)
