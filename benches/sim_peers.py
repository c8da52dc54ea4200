"""MuJoCo and Warp/Newton peers of the cloth benchmark (``benches/sim_bench.py``, ``make bench``).

The same scene and criterion as ``sim_bench.py``: a 0.5 x 0.5 m towel of n x n particles, 50 g,
lying flat at 0.4 m, pinned at two adjacent corners (our particles 0 and n - 1), falling and
swinging onto a ground plane (friction 0.5), output at 120 Hz; each simulator at the fewest
substeps per frame that keep structural strain (our grid's structural edges) below 10 % at every
frame and no particle more than 1 cm into the ground. Timed: CPU seconds of the calling thread
(``time.thread_time``) over the stepping only, per simulated second; model building, kernel
compilation and reading positions back are not timed. Both run on one core.

- MuJoCo (``mujoco`` 4.0): an MJCF ``flexcomp`` grid, ``dim="2"``, continuum elasticity
  (``elastic2d="both"``: Saint Venant-Kirchhoff membrane plus plate bending) with Young's modulus
  and thickness chosen so that the membrane stiffness E t is our ``stretch`` (4000 N/m) and the
  plate bending rigidity E t^3 / 12 is our ``bending`` (3e-5 N m): t = 0.3 mm, E = 13.3 MPa,
  Poisson 0 (so its in-plane shear, E t / 2 = 2000 N/m, is far stiffer than our 60 N/m),
  Rayleigh damping 2e-4 s (our ``damping_time``). ``integrator="discrete"`` (MuJoCo 4.0 no longer
  integrates flex elasticity under ``implicit``/``implicitfast``), ``solver="Newton"``, tolerance
  1e-6; the two corners pinned with ``<pin grid=...>``; frictional contact (condim 3) with the
  plane through the constraint solver, ``solref="0.01 1" solimp=".95 .99 .0001"`` as in MuJoCo's
  own flex models, vertex radius 2 mm; no self-collision. Its ``passive`` flex contact (implicit
  penalty) would allow fewer steps but is frictionless, so it is not used. Mass is equal per
  point (flexcomp's rule), not lumped by area as ours.
- Newton (``newton`` 1.8 on ``warp-lang`` 1.19, device ``cpu``): our mesh and triangles through
  ``ModelBuilder.add_cloth_mesh`` (area-lumped mass, so the particles are ours), triangle FEM
  membrane with Lame parameters mu = lambda = 1500 N/m (membrane Young's modulus
  4 mu (mu + lambda) / (lambda + 2 mu) = 4000 N/m; Newton's triangle models need lambda > 0),
  damping mu x 2e-4 s, dihedral bending ``edge_ke`` = 3e-5 / L^3 for edge length L, pinned
  corners as inactive zero-mass particles, a ground plane with penalty contact (ke 1000 N/m,
  critically damped for one particle, mu 0.5), particle radius 2 mm, no self-contact. Two
  solvers: ``SolverSemiImplicit`` (explicit forces, symplectic Euler; triangle-triangle and
  particle-particle contact off) and ``SolverVBD`` (vertex block descent, 10 iterations).
  Collision detection every substep and one frame's substeps captured as a Warp CPU graph, as in
  Newton's cloth examples.

A missing package is reported, not an error. MuJoCo runs the full 5 s at every size; Newton's
solvers, far costlier, are timed over 1 s at 32^2 and 0.1 s at 64^2 (as ``sim_bench.py`` does for
its peers; marked in the table). A run stops at the first frame that breaks the criterion (its
cost is never reported). Ratios are
against our XPBD at its own fewest substeps, searched again here with ``sim_bench.run_ours``.

Usage: ``python benches/sim_peers.py [--sizes 16 32 64]``; ``sim_bench.py`` runs it after its
own tables.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import sim_bench as bench

Result = tuple[float, float, float]

# Our HAND_TOWEL (clothfold.sim.materials) in the peers' continuum units.
STRETCH, BENDING, DAMPING_TIME = 4000.0, 3e-5, 2e-4
RADIUS, FRICTION = 0.002, 0.5


def peer_duration(n: int) -> float:
    """Simulated time of a costly peer's runs: the full 5 s at 16^2 only, as in ``sim_bench.py``."""
    return {16: bench.DURATION, 32: 1.0}.get(n, 0.1)


def full_duration(n: int) -> float:
    return bench.DURATION


def _frames(
    cloth: bench.Cloth, frames: int, step_frame: Callable[[], None], positions: Callable[[], np.ndarray]
) -> tuple[float, float, float]:
    """Steps ``frames`` frames, timing ``step_frame`` only; stops at the first failing frame."""
    worst, depth, elapsed = 0.0, 0.0, 0.0
    for _ in range(frames):
        start = time.thread_time()
        step_frame()
        elapsed += time.thread_time() - start
        x = positions()
        if not np.all(np.isfinite(x)):
            return elapsed, np.inf, np.inf
        worst = max(worst, bench.strain(cloth, x[None]))
        depth = max(depth, float(-x[:, 2].min()))
        if worst >= bench.STRAIN_LIMIT or depth >= bench.DEPTH_LIMIT:
            break
    return elapsed, worst, depth


# --- MuJoCo flexcomp ------------------------------------------------------------------------


def mujoco_xml(n: int, substeps: int) -> str:
    spacing = bench.SIDE / (n - 1)
    thickness = (12.0 * BENDING / STRETCH) ** 0.5
    return f"""<mujoco>
  <option timestep="{1.0 / (bench.RATE * substeps):.12g}" integrator="discrete" solver="Newton" tolerance="1e-6"/>
  <size memory="{64 + n * n // 8}M"/>
  <worldbody>
    <geom type="plane" size="0 0 1" friction="{FRICTION}"/>
    <flexcomp name="towel" type="grid" dim="2" count="{n} {n} 1" spacing="{spacing:.12g} {spacing:.12g} 1"
              pos="0 0 {bench.HEIGHT}" mass="{bench.MASS}" radius="{RADIUS}">
      <contact selfcollide="none" condim="3" friction="{FRICTION}" solref="0.01 1" solimp=".95 .99 .0001"/>
      <edge equality="false"/>
      <elasticity young="{STRETCH / thickness:.12g}" poisson="0" thickness="{thickness:.12g}" elastic2d="both"
                  damping="{DAMPING_TIME}"/>
      <pin grid="0 0 {n - 1} 0"/>
    </flexcomp>
  </worldbody>
</mujoco>"""


def run_mujoco(n: int, substeps: int, duration: float) -> Result:
    import mujoco

    cloth = bench.towel(n)
    model = mujoco.MjModel.from_xml_string(mujoco_xml(n, substeps))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # flex vertex of each of our particles, found by rest position
    gap = np.linalg.norm(cloth.positions[:, None] - data.flexvert_xpos[None], axis=-1)
    order = gap.argmin(axis=1)
    assert gap.min(axis=1).max() < 1e-9 and len(set(order.tolist())) == len(order)
    pinned = data.flexvert_xpos[order[[0, n - 1]]].copy()

    def step_frame() -> None:
        for _ in range(substeps):
            mujoco.mj_step(model, data)

    elapsed, worst, depth = _frames(cloth, round(duration * bench.RATE), step_frame, lambda: data.flexvert_xpos[order])
    assert np.allclose(data.flexvert_xpos[order[[0, n - 1]]], pinned)
    return elapsed / duration, worst, depth


# --- Newton (Warp, CPU) ---------------------------------------------------------------------


def _newton_scene(
    n: int, substeps: int, solver: str, warm_up: bool
) -> tuple[Callable[[], None], Callable[[], np.ndarray]]:
    import newton
    import warp as wp

    cloth = bench.towel(n)
    edge = bench.SIDE / (n - 1)
    mu = lam = STRETCH * 3.0 / 8.0
    builder = newton.ModelBuilder()
    builder.add_ground_plane()
    builder.add_cloth_mesh(
        pos=wp.vec3(0.0, 0.0, 0.0),
        rot=wp.quat_identity(),
        scale=1.0,
        vel=wp.vec3(0.0, 0.0, 0.0),
        vertices=[wp.vec3(*p) for p in cloth.positions],
        indices=cloth.triangles.reshape(-1).tolist(),
        density=bench.MASS / bench.SIDE**2,
        tri_ke=mu,
        tri_ka=lam,
        tri_kd=mu * DAMPING_TIME,
        edge_ke=BENDING / edge**3,
        edge_kd=0.0,
        particle_radius=RADIUS,
    )
    for p in (0, n - 1):
        builder.particle_mass[p] = 0.0
        builder.particle_flags[p] = builder.particle_flags[p] & ~newton.ParticleFlags.ACTIVE
    if solver == "vbd":
        builder.color(include_bending=True)
    model = builder.finalize(device="cpu")
    model.soft_contact_ke = 1.0e3
    model.soft_contact_kd = 2.0 * (model.soft_contact_ke * bench.MASS / n**2) ** 0.5
    model.soft_contact_mu = FRICTION
    if solver == "vbd":
        sim: newton.solvers.SolverBase = newton.solvers.SolverVBD(model, iterations=10)
    else:
        model.particle_grid = None  # no particle-particle contact
        sim = newton.solvers.SolverSemiImplicit(model, enable_tri_contact=False)
    states = [model.state(), model.state()]
    control = model.control()
    pipeline = newton.CollisionPipeline(model)
    contacts = pipeline.contacts()
    h = 1.0 / (bench.RATE * substeps)

    def frame() -> None:
        for _ in range(substeps):
            states[0].clear_forces()
            pipeline.collide(states[0], contacts)
            sim.step(states[0], states[1], control, contacts, h)
            states.reverse()
        if substeps % 2:  # a captured graph replays fixed buffers: end each frame in the first state
            states[1].assign(states[0])
            states.reverse()

    if warm_up:
        frame()  # loads (and the first time compiles) the kernels, which a graph capture cannot do
    graph = None
    try:
        with wp.ScopedCapture(device="cpu") as capture:
            frame()
        graph = capture.graph
    except Exception:  # no graph capture here: launch kernel by kernel
        graph = None

    def step_frame() -> None:
        if graph is None:
            frame()
        else:
            wp.capture_launch(graph)

    return step_frame, lambda: states[0].particle_q.numpy().astype(np.float64)


def run_newton(n: int, substeps: int, duration: float, solver: str) -> Result:
    # The first scene compiles Warp's kernels and warms the graph; the timed run builds afresh.
    _newton_scene(n, substeps, solver, warm_up=True)
    step_frame, positions = _newton_scene(n, substeps, solver, warm_up=False)
    elapsed, worst, depth = _frames(bench.towel(n), round(duration * bench.RATE), step_frame, positions)
    return elapsed / duration, worst, depth


def run_semi_implicit(n: int, substeps: int, duration: float) -> Result:
    return run_newton(n, substeps, duration, "semi_implicit")


def run_vbd(n: int, substeps: int, duration: float) -> Result:
    return run_newton(n, substeps, duration, "vbd")


PEERS: dict[str, tuple[str, Callable[[int, int, float], Result], list[int], int, Callable[[int], float]]] = {
    # name: (import needed, run, substep candidates, largest size run, simulated time at a size)
    "mujoco flexcomp": ("mujoco", run_mujoco, bench.STEPS, 64, full_duration),
    "newton semi-implicit": ("newton", run_semi_implicit, bench.EXPLICIT, 64, peer_duration),
    "newton vbd (10 it)": ("newton", run_vbd, bench.STEPS, 64, peer_duration),
}


def installed(module: str) -> str | None:
    """The version of ``module``, or None when it cannot be imported."""
    try:
        imported = __import__(module)
    except ImportError:
        return None
    if module == "newton":
        import warp as wp

        wp.config.quiet = True  # no banner, no kernel-load messages
        wp.config.log_level = wp.LOG_WARNING
        return f"{imported.__version__} on warp {wp.__version__}"
    return str(imported.__version__)


def main(sizes: list[int] | None = None) -> None:
    if sizes is None:
        parser = argparse.ArgumentParser(description=__doc__)
        parser.add_argument("--sizes", type=int, nargs="+", default=[16, 32, 64])
        sizes = parser.parse_known_args()[0].sizes
    versions = {name: installed(module) for name, (module, *_) in PEERS.items()}
    for name, version in versions.items():
        print(f"  {name}: {version or 'not installed, not run'}")
    if not any(versions.values()):
        return
    rows = []
    last: dict[str, bench.Found | None] = {"xpbd": None} | dict.fromkeys(PEERS)
    for n in sorted(sizes):
        xpbd_steps = bench.from_previous(bench.STEPS, last["xpbd"])
        found = {"xpbd": bench.fewest_substeps(bench.run_ours, n, xpbd_steps, bench.DURATION)}
        for name, (_, run, candidates, largest, duration) in PEERS.items():
            run_it = versions[name] is not None and n <= largest
            found[name] = (
                bench.fewest_substeps(run, n, bench.from_previous(candidates, last[name]), duration(n))
                if run_it
                else None
            )
        last = found
        rows.append((n, found))
        print(f"  peers measured {n}^2", flush=True)
    names = list(PEERS)
    head = "s/s  substeps strain  ratio"
    print(f"{'size':>6} | {'clothfold xpbd':>28} | " + " | ".join(f"{name:>34}" for name in names))
    print(f"{'':>6} | {'s/s  substeps strain':>28} | " + " | ".join(f"{head:>34}" for _ in names))
    for n, found in rows:
        ours = found["xpbd"]
        mine = f"{ours[1]:8.4f} {ours[0]:5d} {ours[2]:7.3f}" if ours else "not stable"
        cells = []
        for name in names:
            seconds = PEERS[name][4](n)
            note = f" ({seconds:g}s)" if seconds < bench.DURATION else ""
            r = found[name]
            if r is None:
                cells.append(f"{'not stable / not run' + note:>34}")
                continue
            s, cost, worst, _ = r
            ratio = f"{cost / ours[1]:7.1f}x" if ours else ""
            cells.append(f"{cost:8.4f} {s:5d} {worst:7.3f} {ratio:>8}{note}")
        print(f"{n:>4}^2 | {mine:>28} | " + " | ".join(cells))
    print("growth of the peers' cost with N (factor from the previous size; substeps in brackets)")
    for (n, now), (_, before) in zip(rows[1:], rows[:-1], strict=True):
        cells = []
        for name in names:
            a, b = now[name], before[name]
            cells.append(f"{a[1] / b[1]:7.1f}x [{a[0]:>4}]" if a and b else f"{'-':>15}")
        print(f"{n:>4}^2 | " + " | ".join(f"{c:>34}" for c in cells))


if __name__ == "__main__":
    main()
