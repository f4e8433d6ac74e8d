"""Run the tables' grid (variants x seeds): local processes, or a Ray cluster.

    python -m training sweep --configs gp,privileged,no_gp --seeds 0,1,2 [--parallel 1]
    python -m training sweep --configs gp --seeds 0,1,2 --ray ray://head:10001

Each job is the ordinary `python -m training train --config C --seed S`
(its own run directory, logs and final evaluation); a failed job is reported
and the others go on. When all are done, `report` writes the tables.
"""

from __future__ import annotations

import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"


@dataclass(frozen=True)
class Job:
    config: Path
    seed: int
    total_timesteps: int | None = None

    @property
    def name(self) -> str:
        return f"{self.config.stem}__seed{self.seed}"

    def argv(self) -> list[str]:
        a = [sys.executable, "-m", "training", "train", "--config", str(self.config), "--seed", str(self.seed)]
        if self.total_timesteps:
            a += ["--total-timesteps", str(self.total_timesteps)]
        return a


def resolve_config(name: str) -> Path:
    p = Path(name)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p
    for q in (CONFIG_DIR / f"{name}.yaml", CONFIG_DIR / "experiments" / f"{name}.yaml"):
        if q.is_file():
            return q
    known = ", ".join(sorted(c.stem for c in CONFIG_DIR.glob("*.yaml")))
    raise FileNotFoundError(f"config {name!r}: neither a YAML file nor one of {known} (or of configs/experiments/)")


def jobs_for(configs: list[str], seeds: list[int], total_timesteps: int | None = None) -> list[Job]:
    return [Job(resolve_config(c), s, total_timesteps) for c in configs for s in seeds]


def _run_local(job: Job, log_dir: Path) -> tuple[Job, int, float]:
    t0 = time.time()
    with open(log_dir / f"{job.name}.log", "w") as log:
        rc = subprocess.call(job.argv(), stdout=log, stderr=subprocess.STDOUT)
    return job, rc, time.time() - t0


def run_local(jobs: list[Job], parallel: int, log_dir: Path, progress=print) -> list[tuple[Job, int, float]]:
    log_dir.mkdir(parents=True, exist_ok=True)
    results = []
    with ThreadPoolExecutor(max_workers=max(1, parallel)) as pool:
        for job, rc, secs in pool.map(lambda j: _run_local(j, log_dir), jobs):
            status = "ok" if rc == 0 else f"FAILED (exit {rc}), see {log_dir / (job.name + '.log')}"
            progress(f"{job.name}: {status} in {secs / 60:.1f} min")
            results.append((job, rc, secs))
    return results


def run_ray(jobs: list[Job], address: str, cpus_per_job: int, log_dir: Path | None = None, progress=print) -> list[tuple[Job, int, float]]:
    """Each job as one Ray task of ``cpus_per_job`` CPUs. The workers run the
    same command line as the local path (this Python, these config paths), so
    they need this checkout and environment at the same paths (a shared
    filesystem or identical images); each job's output comes back to
    ``log_dir/<job>.log`` on this machine."""
    try:
        import ray
    except ImportError:
        raise RuntimeError("--ray needs Ray on this machine and the cluster: pip install 'ray[default]'") from None
    ray.init(address=address)

    @ray.remote(num_cpus=cpus_per_job)
    def run(argv: list[str]) -> tuple[int, float, str]:
        t0 = time.time()
        p = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        return p.returncode, time.time() - t0, p.stdout

    try:
        futures = {run.remote(j.argv()): j for j in jobs}
        results = []
        while futures:
            done, _ = ray.wait(list(futures), num_returns=1)
            job = futures.pop(done[0])
            rc, secs, output = ray.get(done[0])
            if log_dir is not None:
                log_dir.mkdir(parents=True, exist_ok=True)
                (log_dir / f"{job.name}.log").write_text(output)
            status = "ok" if rc == 0 else f"FAILED (exit {rc}):\n{output[-4000:]}"
            progress(f"{job.name}: {status} in {secs / 60:.1f} min")
            results.append((job, rc, secs))
    finally:
        ray.shutdown()  # disconnects from a cluster; stops an instance this call started
    return results
