"""The maps' scheduler: :func:`compute_maps` runs the seed, the spines and the columns of
every requested map on an executor (:mod:`pipeline.core.executors`), each job submitted as
soon as the one it needs has finished, then repair rounds; finished maps go to the cache."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from tqdm import tqdm

from pipeline.core.executors import Executor, InlineExecutor
from pipeline.stability.maps.axes import MapRequest
from pipeline.stability.maps.cache import MapCache, map_key
from pipeline.stability.maps.document import MapResult
from pipeline.stability.maps.jobs import (ColumnJob, ColumnOut, SeedJob, SpineJob, run_column,
                                          run_seed, run_spine)
from pipeline.stability.maps.options import MapOptions, Method


# A map is finished after at most this many repair rounds.
MAX_REPAIR_ROUNDS = 10


@dataclass
class _MapState:
    """The scheduler's progress on one map: its columns' results as they come in."""

    request: MapRequest
    key: str
    assigns: list[dict]
    cols: list[ColumnOut | None]
    spine: list[np.ndarray | None] | None = None
    submitted: set = field(default_factory=set)
    t0: float = field(default_factory=time.perf_counter)
    tried: set = field(default_factory=set)      # (column, slope index, source column)
    repairs_pending: int = 0
    rounds: int = 0


def _repair_jobs(st: _MapState, spec, options: MapOptions) -> list[ColumnJob]:
    """Repair round: a cell that does not walk next to a walking cell of a neighbour column
    (same slope) is retried from that neighbour's stable fixed point (guards against a
    continuation that jumped to another branch, and fills pockets the spine missed)."""
    jobs = []
    n = len(st.cols)
    for c in range(n):
        col = st.cols[c]
        seeds = []
        for j, cell in enumerate(col.cells):
            if cell.walks:
                continue
            for nb in (c - 1, c + 1):
                if not (0 <= nb < n) or (c, j, nb) in st.tried:
                    continue
                other = st.cols[nb]
                if other.cells[j].walks and other.states[j] is not None:
                    st.tried.add((c, j, nb))
                    seeds.append((j, other.states[j]))
                    break
        if seeds:
            skip = tuple(j for j, cell in enumerate(col.cells) if cell.walks)
            jobs.append(ColumnJob(st.request.axis.name, c, spec, st.assigns[c],
                                  st.request.slopes, seeds, options, skip, False, True))
    return jobs


def _merge_repair(st: _MapState, out: ColumnOut) -> None:
    """A repair job's walking cells replace the column's cells that do not walk."""
    col = st.cols[out.column]
    for j, cell in enumerate(out.cells):
        if cell is not None and cell.walks and not col.cells[j].walks:
            col.cells[j] = cell
            col.states[j] = out.states[j]
            col.stable[j] = out.stable[j]


def seed_order(slopes: Sequence[float], preferred: Sequence[float]) -> tuple[int, ...]:
    """Slope indices nearest to the ``preferred`` slopes first (default: the middle)."""
    s = np.asarray(slopes, dtype=float)
    if len(preferred):
        target = float(np.mean(preferred))
    else:
        target = float(s[len(s) // 2])
    return tuple(int(i) for i in sorted(range(len(s)), key=lambda i: (abs(s[i] - target), i)))


def compute_maps(spec, requests: Sequence[MapRequest], options: MapOptions = MapOptions(), *,
                 executor: Executor | None = None, cache: MapCache | None = None,
                 progress: bool = False) -> dict[str, MapResult]:
    """Compute (or read from ``cache``) every requested map; returns name → MapResult."""
    cache = cache or MapCache(None)
    executor = executor or InlineExecutor()
    results: dict[str, MapResult] = {}
    states: dict[str, _MapState] = {}
    for r in requests:
        key = map_key(spec, r, options)
        hit = cache.get(key)
        if hit is not None:
            results[r.axis.name] = MapResult.from_dict(hit, options, cached=True)
            continue
        assigns = [spec.assignment(r.axis.name, v, options.legs) for v in r.axis.values]
        states[r.axis.name] = _MapState(r, key, assigns, [None] * len(assigns))
    if not states:
        return results
    total = sum(len(s.assigns) * len(s.request.slopes) for s in states.values())
    bar = tqdm(total=total, desc="maps", unit="cell", file=sys.stderr, disable=not progress,
               smoothing=0.05)
    pending: dict[Any, tuple[str, Any]] = {}

    def submit(kind, fn, job, tag):
        pending[executor.submit(fn, job)] = (kind, tag)

    def submit_column(st: _MapState, c: int, seeds):
        st.submitted.add(c)
        submit("column", run_column,
               ColumnJob(st.request.axis.name, c, spec, st.assigns[c], st.request.slopes,
                         seeds, options), st.request.axis.name)

    def wave(st: _MapState) -> None:
        """Submit unsubmitted columns next to finished ones, seeded by the neighbour."""
        n = len(st.assigns)
        for c in range(n):
            if c in st.submitted:
                continue
            for nb in (c - 1, c + 1):
                if 0 <= nb < n and st.cols[nb] is not None:
                    col = st.cols[nb]
                    seeds = [(j, x) for j, x in enumerate(col.states) if x is not None]
                    seeds.sort(key=lambda jx: (not col.stable[jx[0]],))
                    submit_column(st, c, seeds)
                    break

    try:
        if options.method is Method.THESIS:
            for st in states.values():
                for c in range(len(st.assigns)):
                    submit_column(st, c, [])
        else:
            r0 = next(iter(states.values())).request
            submit("seed", run_seed, SeedJob(spec, r0.slopes,
                                             seed_order(r0.slopes, r0.seed_slopes),
                                             options.seed_tries), None)
        while pending:
            done, _ = executor.wait_first(set(pending))
            for fut in done:
                kind, tag = pending.pop(fut)
                out = fut.result()
                if kind == "seed":
                    for st in states.values():
                        if out is None:
                            for c in range(len(st.assigns)):
                                submit_column(st, c, [])
                            continue
                        slope, x = out
                        j = int(np.argmin(np.abs(np.asarray(st.request.slopes) - slope)))
                        submit("spine", run_spine, SpineJob(
                            st.request.axis.name, spec, st.assigns,
                            st.request.axis.design_index, float(st.request.slopes[j]), x), j)
                elif kind == "spine":
                    name, spine = out
                    st = states[name]
                    st.spine = spine
                    for c, x in enumerate(spine):
                        if x is not None:
                            submit_column(st, c, [(tag, x)])
                    if not any(x is not None for x in spine):
                        c = st.request.axis.design_index
                        submit_column(st, c, [])
                else:
                    st = states[out.map_name]
                    if out.repair:
                        _merge_repair(st, out)
                        st.repairs_pending -= 1
                    else:
                        st.cols[out.column] = out
                        bar.update(len(out.cells))
                        wave(st)
                    if all(c is not None for c in st.cols) and st.repairs_pending == 0:
                        rep = (_repair_jobs(st, spec, options)
                               if st.rounds < MAX_REPAIR_ROUNDS else [])
                        if rep:
                            st.rounds += 1
                            st.repairs_pending = len(rep)
                            for job in rep:
                                submit("column", run_column, job, job.map_name)
                            continue
                        res = MapResult(st.request.axis, st.request.slopes,
                                        [c.cells for c in st.cols], options, st.key,
                                        seconds=time.perf_counter() - st.t0)
                        cache.put(st.key, res.to_dict())
                        results[out.map_name] = res
    finally:
        bar.close()
    return {r.axis.name: results[r.axis.name] for r in requests}


__all__ = ["MAX_REPAIR_ROUNDS", "compute_maps", "seed_order"]
