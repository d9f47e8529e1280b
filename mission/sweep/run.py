"""The sweep: every (C1, C2) cell x every perturbed scene, in chunks of one kernel call each,
on a Dask client (or in this process), aggregated per cell."""

import math
from dataclasses import dataclass

from mission.scenario import Scenario
from mission.sweep.aggregate import cell_summary
from mission.sweep.evaluate import evaluate_chunk
from mission.sweep.grid import SweepError
from mission.sweep.scenes import perturbed_scenes

# A kernel call should be big enough to amortise its overhead and small enough that a grid
# spreads over the workers; the chunking depends on the job count only, never on the cluster,
# so a sweep's result is the same wherever it runs.
TARGET_CHUNKS = 32
MAX_VEHICLES_PER_CHUNK = 20_000


@dataclass(frozen=True)
class SweepSettings:
    c1: tuple[float, ...]  # 1/s
    c2: tuple[float, ...]
    n_scenes: int
    duration_s: float
    dt_s: float
    seed: int = 0
    spread_m: float = 10.0  # start positions moved within a disc of this radius
    heading_spread_rad: float = math.pi  # headings turned by up to this (pi: any heading)
    wind: tuple[float, int] | None = None  # (m/s, N): scene k in that wind from 360 k / N deg (mod N)


def chunk_jobs(jobs: list, vehicles_per_job: int) -> list[list]:
    """Contiguous chunks of the job list (scene-major order, so a chunk needs few scenes)."""
    if not jobs:
        return []
    size = max(1, math.ceil(len(jobs) / TARGET_CHUNKS))
    size = min(size, max(1, MAX_VEHICLES_PER_CHUNK // max(1, vehicles_per_job)))
    return [jobs[k : k + size] for k in range(0, len(jobs), size)]


def run_sweep(scenario: Scenario, settings: SweepSettings, client=None, progress=None) -> dict:
    """Run the sweep; return the result dict (`mission sweep --json`). ``client``: a Dask
    ``distributed.Client`` to spread the chunks over, or None to run them here, one by one."""
    if settings.n_scenes < 1:
        raise SweepError("--scenes must be at least 1")
    flyable, dropped = perturbed_scenes(
        scenario, settings.n_scenes, settings.seed, settings.spread_m, settings.heading_spread_rad, settings.wind
    )
    if not flyable:
        raise SweepError(
            f"{scenario.source}: none of the {settings.n_scenes} perturbed scenes is flyable "
            f"(first: scene {dropped[0][0]}: {dropped[0][1]}); try a smaller --spread"
        )
    scenes = dict(flyable)
    n2 = len(settings.c2)
    jobs = [
        (i1 * n2 + i2, k, c1, c2)
        for k in scenes
        for i1, c1 in enumerate(settings.c1)
        for i2, c2 in enumerate(settings.c2)
    ]
    chunks = chunk_jobs(jobs, len(scenario.vehicles))
    results = []
    if client is None:
        for n, chunk in enumerate(chunks, 1):
            results += evaluate_chunk(_scenes_of(scenes, chunk), chunk, settings.duration_s, settings.dt_s)
            if progress is not None:
                progress(n / len(chunks))
    else:
        results = _on_dask(client, scenes, chunks, settings, progress)
    by_cell: dict[int, list] = {}
    for r in sorted(results, key=lambda r: (r.cell, r.scene)):
        by_cell.setdefault(r.cell, []).append(r)
    cells = [
        cell_summary(c1, c2, by_cell.get(i1 * n2 + i2, []))
        for i1, c1 in enumerate(settings.c1)
        for i2, c2 in enumerate(settings.c2)
    ]
    return {
        "scenario": scenario.name,
        "duration": settings.duration_s,
        **({} if settings.wind is None else {"wind": {"speed": settings.wind[0], "directions": settings.wind[1]}}),
        "dt": settings.dt_s,
        "seed": settings.seed,
        "perturbation": {
            "spread_m": settings.spread_m,
            "heading_spread_deg": round(math.degrees(settings.heading_spread_rad), 6),
        },
        "scenes": {
            "requested": settings.n_scenes,
            "flown": len(scenes),
            "dropped": [{"scene": k, "reason": why} for k, why in dropped],
        },
        "c1": [float(c) for c in settings.c1],
        "c2": [float(c) for c in settings.c2],
        "cells": cells,
    }


def _scenes_of(scenes, chunk):
    return {s: scenes[s] for s in sorted({job[1] for job in chunk})}


def _on_dask(client, scenes, chunks, settings, progress):
    from distributed import as_completed

    futures = [
        client.submit(evaluate_chunk, _scenes_of(scenes, chunk), chunk, settings.duration_s, settings.dt_s, pure=False)
        for chunk in chunks
    ]
    results = []
    try:
        for n, future in enumerate(as_completed(futures), 1):
            results += future.result()
            if progress is not None:
                progress(n / len(futures))
    finally:
        client.cancel(futures)
    return results
