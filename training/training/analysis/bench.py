"""Throughput benchmark of the vectorized boat world.

Measures env-steps/s of ``BoatVecEnv`` (N boats in numpy + numba) and of a
gymnasium ``SyncVectorEnv`` over N single-boat envs on the same maps, random
actions, resets included, and the process's peak resident memory -- on a
quiet machine and again beside a CPU-bound neighbour process that the bench
starts itself (two training runs share the cores, or a run and the tests:
that is the condition training meets).
"""

from __future__ import annotations

import contextlib
import os
import platform
import resource
import subprocess
import sys
import time

import numpy as np

from ..sim.mapset import MapSet


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def time_vec_env(env, steps: int, rng: np.random.Generator, warmup: int = 20) -> float:
    n = env.num_envs
    env.reset()
    for _ in range(warmup):
        env.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    actions = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    t0 = time.perf_counter()
    for k in range(steps):
        env.step(actions[k])
    return steps * n / (time.perf_counter() - t0)


def time_sync_vector_env(maps: MapSet, config: dict, n: int, steps: int, rng: np.random.Generator, seed: int = 0) -> float:
    import gymnasium as gym

    from ..envs import make_env

    venv = gym.vector.SyncVectorEnv([lambda i=i: make_env(config, seed=seed + i, maps=maps) for i in range(n)])
    venv.reset(seed=seed)
    for _ in range(5):
        venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    actions = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    t0 = time.perf_counter()
    for k in range(steps):
        venv.step(actions[k])
    rate = steps * n / (time.perf_counter() - t0)
    venv.close()
    return rate


@contextlib.contextmanager
def busy_neighbour():
    """A CPU-bound process beside this one for the block's duration (a
    pure-Python loop: one core, no memory traffic to speak of)."""
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(0.2)  # running before the timing starts
        yield proc.pid
    finally:
        proc.kill()
        proc.wait()


def run_bench(
    maps_dir: str, n_envs: int = 256, steps: int = 400, sync_steps: int = 40, variants=("gp", "privileged", "no_gp"), seed: int = 0, progress=print, neighbour: bool = True
) -> dict:
    """``neighbour``: time every variant a second time beside ``busy_neighbour``
    (``variants.<v>.env_steps_per_s_with_neighbour``, ``env_steps_per_s_with_neighbour``)."""
    from ..envs import make_vec_env

    if n_envs < 1 or steps < 1 or sync_steps < 1:
        raise ValueError(f"--n-envs, --steps and --sync-steps must be >= 1, got {n_envs}, {steps} and {sync_steps}")
    rss_before = _peak_rss_mb()
    maps = MapSet.from_dir(maps_dir, progress=True)
    rng = np.random.default_rng(seed)
    results: dict = {"n_envs": n_envs, "maps": maps.n_maps, "maps_dir": str(maps_dir), "variants": {}, "neighbour_process": bool(neighbour)}
    for variant in variants:
        config = {"variant": variant, "maps_dir": str(maps_dir)}
        env = make_vec_env(n_envs, config, seed=seed, maps=maps)
        rate = time_vec_env(env, steps, rng)
        results["variants"][variant] = {"env_steps_per_s": round(rate, 1)}
        progress(f"  {variant:>12}: {rate:12,.0f} env-steps/s  (BoatVecEnv, N={n_envs}, quiet)")
        if neighbour:
            with busy_neighbour():
                loaded = time_vec_env(env, steps, rng)
            results["variants"][variant]["env_steps_per_s_with_neighbour"] = round(loaded, 1)
            progress(f"  {variant:>12}: {loaded:12,.0f} env-steps/s  (BoatVecEnv, N={n_envs}, beside a CPU-bound process)")
        if variant == variants[0]:
            results["peak_rss_mb_after_vec_env"] = round(_peak_rss_mb(), 1)
        env.close()
    main = variants[0]
    sync = time_sync_vector_env(maps, {"variant": main, "maps_dir": str(maps_dir)}, n_envs, sync_steps, rng, seed)
    progress(f"  {main:>12}: {sync:12,.0f} env-steps/s  (gymnasium SyncVectorEnv of {n_envs} single-boat envs)")
    gp = results["variants"][main]["env_steps_per_s"]
    results.update(
        {
            "variant": main,
            "env_steps_per_s": gp,
            **({"env_steps_per_s_with_neighbour": results["variants"][main]["env_steps_per_s_with_neighbour"]} if neighbour else {}),
            "sync_vector_env_steps_per_s": round(sync, 1),
            "speedup_vs_sync_vector_env": round(gp / sync, 1),
            "peak_rss_mb": round(_peak_rss_mb(), 1),
            "peak_rss_mb_at_start": round(rss_before, 1),
            "timed_steps": steps,
            "cpu_count": os.cpu_count(),
            "machine": platform.machine(),
            "python": platform.python_version(),
        }
    )
    try:
        from ..sim.fast_belief import numba_threads

        results["numba_threads"] = numba_threads()  # what the belief kernels use (ASV_NUMBA_THREADS)
    except ImportError:
        pass
    return results


def sac_gradient_rate(net_arch: list[int], threads: int, batch_size: int = 256, obs_size: int = 60, steps: int = 500, matmul_dtype: str = "float32") -> float:
    """SB3 SAC gradient steps per second for a network size, torch thread
    count and hidden layers' dtype (``training.learn.precision``; random
    transitions in the buffer: the cost of ``train`` alone)."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import Logger

    class Noise(gym.Env):
        observation_space = gym.spaces.Box(-1, 1, (obs_size,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

        def reset(self, seed=None, options=None):
            return np.zeros(obs_size, np.float32), {}

        def step(self, action):
            return self.observation_space.sample(), 0.0, False, False, {}

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        m = SAC("MlpPolicy", Noise(), batch_size=batch_size, policy_kwargs={"net_arch": list(net_arch)}, learning_starts=0, buffer_size=5000, device="cpu", seed=0)
        m.set_logger(Logger(None, []))
        from ..learn.precision import set_matmul_dtype

        set_matmul_dtype(m.policy, matmul_dtype)
        m.learn(2 * batch_size)
        m.train(gradient_steps=20, batch_size=batch_size)  # warm-up
        t = time.perf_counter()
        m.train(gradient_steps=steps, batch_size=batch_size)
        return steps / (time.perf_counter() - t)
    finally:
        torch.set_num_threads(before)


def run_sac_bench(archs=((256, 256), (128, 128), (64, 64)), threads=(2, 1), steps: int = 500, progress=print, dtypes=None) -> dict:
    """Every network size on every thread count, float32 and (on a CPU with it in hardware) bfloat16 hidden layers."""
    from ..learn.precision import bf16_supported

    if dtypes is None:
        dtypes = ("float32", "bfloat16") if bf16_supported() else ("float32",)
    rows = []
    for arch in archs:
        for th in threads:
            for dt in dtypes:
                rate = sac_gradient_rate(list(arch), th, steps=steps, matmul_dtype=dt)
                progress(f"SAC {'x'.join(map(str, arch))}, {th} torch thread(s), {dt}: {rate:.1f} gradient steps/s")
                rows.append({"net_arch": list(arch), "torch_threads": th, "matmul_dtype": dt, "gradient_steps_per_s": round(rate, 1)})
    return {"sac_gradient_steps": rows, "batch_size": 256, "cpu_count": os.cpu_count()}
