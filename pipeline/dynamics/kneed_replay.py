"""Recording and replaying a kneed walker's step (:meth:`pipeline.dynamics.kneed
.KneedWalker.replayer`).

A fast-engine step records, per phase, the decisions of its integrator calls
(:class:`StepTape`: DOPRI5 step sizes; BDF step sizes, orders, Newton iteration counts and
LUs; the event that ended each call). Replaying re-runs exactly those operations from a
nearby start, each call ending on its recorded event's root: a smooth function of the
start, whose finite differences are exact for that discretisation (the adaptive
integration's own map jumps with its decisions).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.numerics.bdf import OP_STEP
from pipeline.dynamics.numerics.dopri5 import STATUS_EVENT, STATUS_NONFINITE, STATUS_TEND


@dataclass
class Segment:
    """The decisions of one integrator call within a phase (see :class:`StepTape`)."""

    bdf: bool
    event: int            # the event that ended it; -1: it ended at a fixed time
    tau0: float           # event time − start of the last step [s]
    steps: tuple          # DOPRI5: (hs,); BDF: (ops, lus, pivs)


@dataclass
class PhaseTape:
    """One phase of a recorded step: its mode, the accumulators it reached, and its
    integrator calls (a DOPRI5 segment may precede the BDF's, ``stiff_start_decays``)."""

    mode: np.ndarray      # (5,) int: kneed_eom's mode flags
    acc: np.ndarray       # (N_ACC,): the recorded phase's accumulator maxima
    segments: list        # [Segment]


@dataclass
class StepTape:
    """What a fast-engine step decided (per phase: step sizes, BDF orders, Newton counts
    and LUs, the event that ended it), to replay the step from nearby section states
    (:meth:`pipeline.dynamics.kneed.KneedWalker.replayer`). ``replaying`` False records,
    True replays."""

    phases: list = field(default_factory=list)
    replaying: bool = False
    cursor: int = 0
    complete: bool = True       # False: a buffer overflowed, or a phase ended otherwise


def record_segment(bdf: bool, out, t0: float, buffers) -> Segment | None:
    """The :class:`Segment` of an integrator call from ``t0`` that returned ``out`` with
    the tape ``buffers`` (BDF: ``bdf.new_tape``; DOPRI5: ``dopri5.new_tape``); None when it
    did not end at an event or ``t_end``, or a buffer overflowed."""
    st, ev, t = out[:3]
    if st not in (STATUS_EVENT, STATUS_TEND):
        return None
    event = int(ev) if st == STATUS_EVENT else -1
    if bdf:
        ops, lus, pivs, n = buffers
        if n[2]:
            return None
        ops = ops[:n[0]].copy()
        starts = [t0] + [r[1] for r in ops if r[0] == OP_STEP]
        t_last = starts[-2] if len(starts) > 1 else t0
        return Segment(True, event, float(t - t_last),
                        (ops, lus[:n[1]].copy(), pivs[:n[1]].copy()))
    hs, n = buffers
    if n[1]:
        return None
    hs = hs[:n[0]].copy()
    t_last = t0
    for h in hs:
        t_last = t_last + h
    return Segment(False, event, float(t - t_last), (hs,))


def nonfinite_result(t0, y0):
    """An integrator's return value for a phase that failed at its start (t0, y0)."""
    return STATUS_NONFINITE, -1, t0, y0, np.full(E.N_ACC, -np.inf), None, None, 0


def replay_phase(y0, t0, p, mode, kp, tape: StepTape):
    """Replay the tape's next phase from (t0, y0): its segments' recorded steps, each
    ending on its own event's root. Returns the integrator's 8-tuple (with the recorded
    accumulators), non-finite when the mode differs from the recorded one, the tape has
    no phase left, or a replay fails."""
    if tape.cursor >= len(tape.phases):
        return nonfinite_result(t0, y0)
    ph = tape.phases[tape.cursor]
    tape.cursor += 1
    if not np.array_equal(ph.mode, mode):
        return nonfinite_result(t0, y0)
    t, y = t0, y0
    for sg in ph.segments:
        if sg.bdf:
            ok, t, y = E.replay_stiff(y, t, *sg.steps, sg.event, sg.tau0, p, mode, kp)
        else:
            ok, t, y = E.replay_fast(y, t, sg.steps[0], sg.event, sg.tau0, p, mode, kp)
        if not ok:
            return nonfinite_result(t0, y0)
    return STATUS_EVENT, ph.segments[-1].event, t, y, ph.acc.copy(), None, None, 0
