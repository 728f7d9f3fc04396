"""Benchmark: 3D MuJoCo walks (pipeline/sim3d/ramps.py) vs real time on this machine.

1. ``pdw ramp``-equivalent runs of the three ramps (they end at the first fall).
2. The inner loop alone (knee-stop forces + mj_step, contacts on ramp 3's ground) for
   20 s of simulated time from the planar start, without stopping at a fall.
Prints simulated time / wall time (the real-time factor, > 1 = faster than real time).

    .venv/bin/python benchmarks/bench_ramp.py
"""

import math
import time
from pathlib import Path

import mujoco

from pipeline.sim3d import mjcf, ramps
from pipeline.design.build import compute


def main() -> None:
    r = compute(Path("bom"), progress=False)
    spec = mjcf.design_spec(r)
    params = r.derivation.walker
    print(f"mujoco {mujoco.__version__}, timestep {mjcf.TIMESTEP_S} s")
    for n in (1, 2, 3):
        surf = ramps.ramp_surface(ramps.RAMPS[n])
        st = ramps.planar_start(params, surf.plateau_slopes_rad[0])
        res = ramps.simulate(spec, params, surf, st)
        print(f"ramp {n}: {res.outcome.value} after {res.n_steps} steps; {res.t_end_s:.2f} s "
              f"simulated in {res.wall_s:.3f} s wall: {res.t_end_s / res.wall_s:.1f}x real time")
    surf = ramps.ramp_surface(ramps.RAMPS[3])
    st = ramps.planar_start(params, surf.plateau_slopes_rad[0])
    m = mujoco.MjModel.from_xml_string(mjcf.mjcf_xml(spec, surf.pieces))
    d = mujoco.MjData(m)
    qpos, qvel = ramps.state_3d(params, st, surf)
    for name, v in qpos.items():
        j = m.joint(name).id
        d.qpos[m.jnt_qposadr[j]] = v
        d.qvel[m.jnt_dofadr[j]] = qvel[name]
    knees = [(m.jnt_qposadr[m.joint(s.joint).id], m.jnt_dofadr[m.joint(s.joint).id], s.k, s.d,
              s.stop_rad) for s in spec.knee_stops]
    n_steps = int(round(20.0 / m.opt.timestep))
    t0 = time.perf_counter()
    for _ in range(n_steps):
        for qa, va, k, dd, stop in knees:
            delta = d.qpos[qa] - stop
            on = delta > 0.0 and -k * delta - dd * d.qvel[va] < 0.0
            d.qfrc_applied[va] = -k * delta if on else 0.0
            m.dof_damping[va] = dd if on else 0.0
        mujoco.mj_step(m, d)
    wall = time.perf_counter() - t0
    print(f"inner loop: {d.time:.1f} s simulated in {wall:.2f} s wall "
          f"({1e6 * wall / n_steps:.1f} us per {m.opt.timestep * 1e3:g} ms step): "
          f"{d.time / wall:.1f}x real time")
    full = sum(len(ramps.RAMPS[i].slopes_deg) * ramps.RAMPS[i].plateau_m for i in (1, 2, 3))
    est = full / 0.4  # s of walking at ~0.4 m/s
    print(f"all three ramps walked end to end (~{full:.0f} m, ~{est:.0f} s at 0.4 m/s) would take "
          f"~{est * wall / d.time:.0f} s wall")


if __name__ == "__main__":
    main()
