"""Cloth simulator benchmark against its peers (``make bench``).

The scene of issue 3: a 0.5 x 0.5 m towel of n x n particles (n = 16, 32, 64), lying flat at
0.4 m, pinned at two adjacent corners, falls and swings for 5 s onto a ground plane; output at
120 Hz. Each simulator runs at the fewest substeps per frame that keep it stable: structural
strain below 10 % at every frame and no particle more than 1 cm into the ground. Printed: CPU
seconds per simulated second (process time of the one thread doing the work, so that other jobs
on a shared machine do not inflate it), the substeps found, the strain, and each peer's ratio
to ours.

Ours is run twice: XPBD (the default integrator) and projective dynamics (``integrator="pd"``,
10 local-global iterations per substep), both with air drag and self-collision on. A third,
implicit Euler with conjugate gradients (``integrator="implicit"``, default CG settings), is
printed in a table of its own after the growth table, with its ratios to XPBD and PD. Peers: a
vectorised numpy mass-spring with symplectic Euler (the same springs and masses as ours), and
PyBullet's btSoftBody cloth (mass-spring soft body, anchors at the two corners, a plane). MuJoCo's
flexcomp cloth and Newton's (Warp, CPU) semi-implicit and VBD cloth follow in a table of their own
(``sim_peers.py``, the optional ``[bench]`` extras; a missing one is reported). Everything runs on one core
(``RAYON_NUM_THREADS=1``; one simulation at a time, so ours is single-threaded anyway).

The substep search of each simulator starts at the count it needed at the previous (smaller)
size: the substeps a criterion needs do not fall as the mesh gets finer. A second table gives
the growth of cost with N: the factor from each size to the next (N x4).

Usage: ``python benches/sim_bench.py [--sizes 16 32 64 [128]]`` (128 runs ours only).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable

import numpy as np

os.environ.setdefault("RAYON_NUM_THREADS", "1")

from clothfold.exceptions import SimulationError
from clothfold.sim import Air, Cloth, Grasp, Scene, Table, simulate

SIDE, MASS, HEIGHT, DURATION, RATE = 0.5, 0.05, 0.4, 5.0, 120.0
STRAIN_LIMIT, DEPTH_LIMIT = 0.10, 0.01
# Substep candidates of the implicit and position-based simulators: every count up to 12, then
# coarser; and of the explicit ones, which need hundreds.
STEPS = [*range(1, 13), 16, 20, 24, 32, 48, 64]
EXPLICIT = [10, 15, 20, 30, 40, 60, 80, 120, 160, 240, 320, 480, 640, 960, 1280, 1920, 2560]


def towel(n: int) -> Cloth:
    return Cloth.grid(SIDE, SIDE, n, n, mass=MASS, origin=(0.0, 0.0, HEIGHT), markers=None)


def strain(cloth: Cloth, x: np.ndarray) -> float:
    s = cloth.springs()
    keep = s["kinds"] == 0
    i, j = s["pairs"][keep].T
    return float((np.linalg.norm(x[:, j] - x[:, i], axis=-1) / s["rest"][keep] - 1.0).max())


# --- ours -------------------------------------------------------------------------------------


def run_ours(n: int, substeps: int, duration: float, integrator: str = "xpbd") -> tuple[float, float, float]:
    cloth = towel(n)
    hold = [Grasp([0], cloth.positions[[0]]), Grasp([n - 1], cloth.positions[[n - 1]])]
    scene = Scene(table=Table(top=0.0, friction=0.5), air=Air(), self_collision=True)
    start = time.process_time()
    try:
        r = simulate(
            cloth, scene, hold, duration=duration, substeps=substeps, record=("positions",), integrator=integrator
        )  # type: ignore[arg-type]
    except SimulationError:
        return (time.process_time() - start) / duration, np.inf, np.inf
    cpu = time.process_time() - start
    assert r.positions is not None
    depth = float(-(r.positions[:, :, 2].min()))
    return cpu / duration, r.stats.max_strain, depth


# --- numpy symplectic Euler -----------------------------------------------------------------


def run_pd(n: int, substeps: int, duration: float) -> tuple[float, float, float]:
    return run_ours(n, substeps, duration, "pd")


def run_implicit(n: int, substeps: int, duration: float) -> tuple[float, float, float]:
    """Implicit Euler + CG (``integrator="implicit"``) at its default CG tolerance and cap."""
    return run_ours(n, substeps, duration, "implicit")


def run_numpy(n: int, substeps: int, duration: float) -> tuple[float, float, float]:
    with np.errstate(all="ignore"):
        return _run_numpy(n, substeps, duration)


def _run_numpy(n: int, substeps: int, duration: float) -> tuple[float, float, float]:
    cloth = towel(n)
    s = cloth.springs()
    i, j = s["pairs"].T
    k, c, rest = s["stiffness"], s["damping"], s["rest"]
    m = cloth.masses[:, None]
    x = cloth.positions.copy()
    v = np.zeros_like(x)
    free = np.ones((len(x), 1))
    free[[0, n - 1]] = 0.0
    h = 1.0 / (RATE * substeps)
    g = np.array([0.0, 0.0, -9.81])
    frames = round(duration * RATE)
    worst, depth = 0.0, 0.0
    start = time.process_time()
    for _ in range(frames):
        for _ in range(substeps):
            d = x[j] - x[i]
            length = np.linalg.norm(d, axis=1)
            u = d / length[:, None]
            f = (k * (length - rest) + c * ((v[j] - v[i]) * u).sum(1))[:, None] * u
            nodes = len(x)
            force = np.column_stack(
                [np.bincount(i, f[:, a], minlength=nodes) - np.bincount(j, f[:, a], minlength=nodes) for a in range(3)]
            )
            v += h * (g + force / m) * free
            x += h * v
            low = x[:, 2] < 0.0
            depth = max(depth, float(-x[low, 2].min())) if low.any() else depth
            x[low, 2] = 0.0
            v[low, 2] = np.maximum(v[low, 2], 0.0)
        if not np.all(np.isfinite(x)):
            return time.process_time() - start, np.inf, np.inf
        worst = max(worst, strain(cloth, x[None]))
    return (time.process_time() - start) / duration, worst, depth


# --- PyBullet btSoftBody ----------------------------------------------------------------------


def run_pybullet(n: int, substeps: int, duration: float) -> tuple[float, float, float]:
    import pybullet as p
    import pybullet_data

    cloth = towel(n)
    client = p.connect(p.DIRECT)
    try:
        p.resetSimulation(physicsClientId=client)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.loadURDF("plane.urdf", physicsClientId=client)
        with tempfile.NamedTemporaryFile("w", suffix=".obj", delete=False) as f:
            for q in cloth.positions - [0.0, 0.0, HEIGHT]:
                f.write(f"v {q[0]:.9f} {q[1]:.9f} {q[2]:.9f}\n")
            for t in cloth.triangles + 1:
                f.write(f"f {t[0]} {t[1]} {t[2]}\n")
            path = f.name
        body = p.loadSoftBody(
            path,
            basePosition=[0, 0, HEIGHT],
            mass=MASS,
            useMassSpring=1,
            useBendingSprings=1,
            springElasticStiffness=400,
            springDampingStiffness=0.1,
            springBendingStiffness=1,
            useSelfCollision=0,
            collisionMargin=0.002,
            frictionCoeff=0.5,
            physicsClientId=client,
        )
        os.unlink(path)
        p.createSoftBodyAnchor(body, 0, -1, -1, physicsClientId=client)
        p.createSoftBodyAnchor(body, n - 1, -1, -1, physicsClientId=client)
        p.setTimeStep(1.0 / (RATE * substeps), physicsClientId=client)
        frames = round(duration * RATE)
        worst, depth = 0.0, 0.0
        elapsed = 0.0
        for _ in range(frames):
            start = time.process_time()
            for _ in range(substeps):
                p.stepSimulation(physicsClientId=client)
            elapsed += time.process_time() - start
            _, verts = p.getMeshData(body, -1, flags=p.MESH_DATA_SIMULATION_MESH, physicsClientId=client)
            x = np.asarray(verts)
            if x.shape != cloth.positions.shape or not np.all(np.isfinite(x)):
                return elapsed / duration, np.inf, np.inf
            worst = max(worst, strain(cloth, x[None]))
            depth = max(depth, float(-x[:, 2].min()))
        return elapsed / duration, worst, depth
    finally:
        p.disconnect(client)


Found = tuple[int, float, float, float]


def fewest_substeps(
    run: Callable[[int, int, float], tuple[float, float, float]], n: int, candidates: list[int], duration: float
) -> Found | None:
    for s in candidates:
        cost, worst, depth = run(n, s, duration)
        if worst < STRAIN_LIMIT and depth < DEPTH_LIMIT:
            return s, cost, worst, depth
    return None


def from_previous(candidates: list[int], previous: Found | None) -> list[int]:
    """The candidates from the count found at the previous size on."""
    return [s for s in candidates if previous is None or s >= previous[0]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 32, 64])
    args = parser.parse_args()
    rows = []
    implicit: list[tuple[int, Found | None, Found | None, Found | None]] = []
    last: dict[str, Found | None] = {"xpbd": None, "pd": None, "numpy": None, "bullet": None}
    for n in sorted(args.sizes):
        ours = fewest_substeps(run_ours, n, from_previous(STEPS, last["xpbd"]), DURATION)
        pd = fewest_substeps(run_pd, n, from_previous(STEPS, last["pd"]), DURATION) if n <= 64 else None
        # The explicit peer needs hundreds of substeps beyond 16^2: it is timed over a shorter
        # run there (marked in the table), as is PyBullet, which is not run at 64^2 at all.
        peer_duration = {16: DURATION, 32: 1.0}.get(n, 0.1)
        numpy_peer = (
            fewest_substeps(run_numpy, n, from_previous(EXPLICIT, last["numpy"]), peer_duration) if n <= 64 else None
        )
        bullet = (
            fewest_substeps(run_pybullet, n, from_previous(STEPS + [96, 128], last["bullet"]), peer_duration)
            if n <= 32
            else None
        )
        last = {"xpbd": ours, "pd": pd, "numpy": numpy_peer, "bullet": bullet}
        rows.append((n, ours, pd, numpy_peer, bullet, peer_duration))
        previous = implicit[-1][1] if implicit else None
        found = fewest_substeps(run_implicit, n, from_previous(STEPS, previous), DURATION) if n <= 64 else None
        implicit.append((n, found, ours, pd))
        print(f"  measured {n}^2", flush=True)
    head = "s/s  substeps strain  ratio"
    print(
        f"{'size':>6} | {'clothfold xpbd':>28} | {'clothfold pd (10 it)':>34} | "
        f"{'numpy symplectic Euler':>34} | {'pybullet btSoftBody':>34}"
    )
    print(f"{'':>6} | {'s/s  substeps strain':>28} | {head:>34} | {head:>34} | {head:>34}")

    def cell(r: Found | None, base: float | None, note: str = "") -> str:
        if r is None:
            return f"{'not stable / not run' + note:>34}"
        s, cost, worst, _ = r
        ratio = f"{cost / base:7.1f}x" if base else ""
        return f"{cost:8.4f} {s:5d} {worst:7.3f} {ratio:>8}{note}"

    for n, ours, pd, numpy_peer, bullet, peer_duration in rows:
        base = ours[1] if ours else None
        note = f" ({peer_duration:g}s)" if peer_duration < DURATION else ""
        mine = f"{ours[1]:8.4f} {ours[0]:5d} {ours[2]:7.3f}" if ours else "not stable"
        print(
            f"{n:>4}^2 | {mine:>28} | {cell(pd, base):>34} | {cell(numpy_peer, base, note):>34} | "
            f"{cell(bullet, base, note):>34}"
        )
    print(
        "floors (issue 3): <= 0.01 s/s at 16^2, <= 0.09 at 32^2, <= 0.5 at 64^2; "
        "MuJoCo and Warp/Newton: the table below; pybullet at 64^2 not run (issue: 20.2 s/s)"
    )
    print()
    print("growth of cost with N (factor from the previous size, N x4; substeps in brackets)")
    print(f"{'size':>6} | {'xpbd':>14} | {'pd':>14} | {'numpy':>14} | {'pybullet':>14}")
    for (n, *now), (_, *before) in zip(rows[1:], rows[:-1], strict=True):
        cells = []
        for a, b in zip(now[:4], before[:4], strict=True):
            cells.append(f"{a[1] / b[1]:7.1f}x [{a[0]:>3}]" if a and b else f"{'-':>14}")
        print(f"{n:>4}^2 | " + " | ".join(f"{c:>14}" for c in cells))
    print_implicit(implicit)


def print_implicit(implicit: list[tuple[int, Found | None, Found | None, Found | None]]) -> None:
    """The third of ours, implicit Euler + CG, against XPBD and PD at the same sizes."""
    print()
    print("clothfold implicit Euler + CG (default tolerance 1e-3, at most 200 iterations)")
    print(f"{'size':>6} | {'s/s':>8} {'substeps':>8} {'strain':>7} | {'/ xpbd':>7} {'/ pd':>7} | {'growth':>7}")
    before: Found | None = None
    for n, found, ours, pd in implicit:
        if found is None:
            print(f"{n:>4}^2 | {'not stable':>25} |")
            before = None
            continue
        s, cost, worst, _ = found
        ratios = [f"{cost / r[1]:6.1f}x" if r else f"{'-':>7}" for r in (ours, pd)]
        growth = f"{cost / before[1]:6.1f}x" if before else f"{'-':>7}"
        print(f"{n:>4}^2 | {cost:8.4f} {s:8d} {worst:7.3f} | {ratios[0]} {ratios[1]} | {growth}")
        before = found


if __name__ == "__main__":
    main()
    print()
    import sim_peers

    sim_peers.main()
