"""Throughput benchmark of the vectorized boat world.

Measures env-steps/s of ``BoatVecEnv`` (N boats in numpy + numba) and of a
gymnasium ``SyncVectorEnv`` over N single-boat envs on the same maps, random
actions, resets included, and the process's peak resident memory.
"""

from __future__ import annotations

import os
import platform
import resource
import time

import numpy as np

from .mapset import MapSet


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

    from .envs import make_env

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


def run_bench(maps_dir: str, n_envs: int = 256, steps: int = 400, sync_steps: int = 40, variants=("gp", "privileged", "no_gp"), seed: int = 0, progress=print) -> dict:
    from .envs import make_vec_env

    rss_before = _peak_rss_mb()
    maps = MapSet.from_dir(maps_dir, progress=True)
    rng = np.random.default_rng(seed)
    results: dict = {"n_envs": n_envs, "maps": maps.n_maps, "maps_dir": str(maps_dir), "variants": {}}
    for variant in variants:
        config = {"variant": variant, "maps_dir": str(maps_dir)}
        env = make_vec_env(n_envs, config, seed=seed, maps=maps)
        rate = time_vec_env(env, steps, rng)
        results["variants"][variant] = {"env_steps_per_s": round(rate, 1)}
        progress(f"  {variant:>12}: {rate:12,.0f} env-steps/s  (BoatVecEnv, N={n_envs})")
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
        import numba

        results["numba_threads"] = numba.get_num_threads()
    except ImportError:
        pass
    return results
