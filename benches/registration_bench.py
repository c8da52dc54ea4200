"""Registration benchmark: clothfold's ICP and reward against Open3D, small_gicp and numpy/scipy.

One run, one table, single thread everywhere (RAYON_NUM_THREADS / OMP_NUM_THREADS = 1, small_gicp
num_threads=1). Medians of repeated calls. Peers that are not installed are reported as missing
(install them with ``pip install -c constraints.txt open3d small_gicp``; Open3D also needs
Debian's libusb-1.0-0).

Run: python benches/registration_bench.py [--quick]
"""

from __future__ import annotations

import os

os.environ.setdefault("RAYON_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from clothfold.registration import icp, min_icp_error, min_icp_errors, ring_permutations
from clothfold.testing import apply_transform as apply
from clothfold.testing import folded_towel, random_final, random_rigid

CORNERS = [0, 9, 14, 23]

try:
    import open3d as o3d

    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
except Exception as exc:  # a missing peer is reported, not fatal
    o3d = None
    O3D_WHY = f"{type(exc).__name__}: {exc}"
try:
    import small_gicp
except Exception as exc:
    small_gicp = None
    SG_WHY = f"{type(exc).__name__}: {exc}"


def centroid_start(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = target.mean(0) - source.mean(0)
    return m


def numpy_icp(source: np.ndarray, target: np.ndarray, iterations: int = 50, tol: float = 1e-6) -> np.ndarray:
    """Plain point-to-point ICP with scipy's k-d tree and Rotation.align_vectors."""
    tree = cKDTree(target)
    m = centroid_start(source, target)
    prev = np.inf
    for _ in range(iterations):
        moved = apply(m, source)
        d, j = tree.query(moved)
        if abs(prev - d.mean()) <= tol:
            break
        prev = d.mean()
        cs, ct = source.mean(0), target[j].mean(0)
        r, _ = Rotation.align_vectors(target[j] - ct, source - cs)
        m = np.eye(4)
        m[:3, :3] = r.as_matrix()
        m[:3, 3] = ct - r.apply(cs)
    return m


def open3d_icp(source: np.ndarray, target: np.ndarray, iterations: int = 50) -> np.ndarray:
    s = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(source))
    t = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(target))
    r = o3d.pipelines.registration.registration_icp(
        s,
        t,
        10.0,
        centroid_start(source, target),
        o3d.pipelines.registration.TransformationEstimationPointToPoint(),
        o3d.pipelines.registration.ICPConvergenceCriteria(1e-6, 1e-6, iterations),
    )
    return np.asarray(r.transformation)


def small_gicp_icp(source: np.ndarray, target: np.ndarray, iterations: int = 50) -> np.ndarray:
    s, t = small_gicp.PointCloud(source), small_gicp.PointCloud(target)
    r = small_gicp.align(
        t,
        s,
        small_gicp.KdTree(t),
        init_T_target_source=centroid_start(source, target),
        registration_type="ICP",
        max_correspondence_distance=10.0,
        num_threads=1,
        max_iterations=iterations,
    )
    return np.asarray(r.T_target_source)


def ours_plain(source: np.ndarray, target: np.ndarray, iterations: int = 50) -> np.ndarray:
    return icp(source, target, restarts=1, max_iterations=iterations).transform


def ours_auto(source: np.ndarray, target: np.ndarray, iterations: int = 50) -> np.ndarray:
    return icp(source, target, max_iterations=iterations).transform


def median_time(fn: Callable[[], object], min_time: float = 0.3, min_runs: int = 5) -> float:
    """Median seconds per call over batches lasting at least ~min_time in total."""
    fn()
    t0 = time.perf_counter()
    fn()
    once = max(time.perf_counter() - t0, 1e-7)
    per_batch = max(1, int(0.02 / once))
    batches = max(min_runs, int(min_time / (once * per_batch)))
    times = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(per_batch):
            fn()
        times.append((time.perf_counter() - t0) / per_batch)
    return statistics.median(times)


def peers() -> dict[str, Callable[..., np.ndarray] | None]:
    return {
        "clothfold, 1 start": ours_plain,
        "clothfold, auto restarts": ours_auto,
        "Open3D 0.20 point-to-point": open3d_icp if o3d is not None else None,
        "small_gicp ICP": small_gicp_icp if small_gicp is not None else None,
        "numpy/scipy ICP": numpy_icp,
    }


def random_folded(rng: np.random.Generator) -> np.ndarray:
    return folded_towel(rng.uniform(0.6, 1.0), rng.uniform(0.3, 0.55), rng.uniform(0.25, 0.4), rng.uniform(0.5, 2.1))


def towel_pair(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    towel = random_folded(rng)
    truth = random_rigid(rng, max_angle=np.radians(30), max_shift=0.2)
    return towel + rng.normal(0, 1e-3, towel.shape), apply(truth, towel) + rng.normal(0, 1e-3, towel.shape), truth


def section_small(trials: int) -> None:
    rng = np.random.default_rng(0)
    src, dst, _ = towel_pair(rng)
    pairs = [towel_pair(np.random.default_rng(100 + i)) for i in range(trials)]
    print("\n## 28-marker towel frames, rotated up to 30 deg, 1 mm noise")
    print(f"{'method':30} {'one ICP (us)':>13} {'vs ours':>8} {'true pose reached':>18}")
    base = None
    for name, fn in peers().items():
        if fn is None:
            print(f"{name:30} {'not installed':>13}")
            continue
        t = median_time(lambda fn=fn: fn(src, dst)) * 1e6
        base = base or t
        hits = 0
        for s, d, truth in pairs:
            m = fn(s, d)
            angle = (Rotation.from_matrix(m[:3, :3]) * Rotation.from_matrix(truth[:3, :3]).inv()).magnitude()
            hits += angle < np.radians(2)
        print(f"{name:30} {t:13.1f} {t / base:8.2f} {hits / trials:17.1%}")


def section_reward(n_train: int = 80) -> None:
    rng = np.random.default_rng(1)

    def final_frame() -> np.ndarray:
        yaw = Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix()
        m = np.eye(4)
        m[:3, :3] = yaw
        m[:3, 3] = rng.uniform(-0.2, 0.2, 3) * [1, 1, 0]
        return apply(m, random_folded(rng)) + rng.normal(0, 1e-3, (28, 3))

    training = np.stack([final_frame() for _ in range(n_train)])
    queries = [final_frame() for _ in range(40)]
    perms = ring_permutations(28, CORNERS)
    print(f"\n## The reward over {n_train} training finals (Algorithm 1), one query")
    print(f"{'method':34} {'reward (ms)':>12}")
    q = queries[0]
    rows = {
        "ICP, 1 start": {"restarts": 1},
        "ICP, auto restarts": {},
        "ICP, 24 starts": {"restarts": 24},
        "labelled, 4 ring relabelings": {"method": "labelled", "permutations": perms},
    }
    for name, opts in rows.items():
        t = median_time(lambda opts=opts: min_icp_error(training, q, **opts)) * 1e3
        print(f"{name:34} {t:12.3f}")
    for name, fn in (("Open3D, 80 ICPs", open3d_icp if o3d else None), ("small_gicp, 80 ICPs", small_gicp_icp)):
        if fn is None or (fn is small_gicp_icp and small_gicp is None):
            continue
        t = median_time(lambda fn=fn: [fn(f, q) for f in training], min_time=0.5, min_runs=3) * 1e3
        print(f"{name:34} {t:12.3f}")

    print("\n## Reward agreement over 40 queries (reference: ICP with 24 starts)")
    ref = [min_icp_error(training, q, restarts=24) for q in queries]
    for name, opts in rows.items():
        res = [min_icp_error(training, q, **opts) for q in queries]
        over = [1000 * (r[0] - f[0]) for r, f in zip(res, ref, strict=True)]
        differ = np.mean([r[1] != f[1] for r, f in zip(res, ref, strict=True)])
        print(
            f"{name:34} error over reference: median {np.median(over):6.2f} mm, "
            f"max {np.max(over):6.2f} mm; other nearest towel in {differ:5.1%}"
        )


def section_square(queries: int, n_train: int = 80) -> None:
    """The reward on near-square towels, before and after in one run: ``restarts="all"`` (every
    training frame from all 24 axis orders, the search the default ran whenever two principal
    variances were close) against the default, which starts only from the ambiguous orders and
    skips frames by an exact lower bound. Then how often the default keeps the global optimum,
    judged by a 100-start search (the 24 orders and 75 rotations of a grid over SO(3))."""
    print(f"\n## The reward on towels from 1:1 to 2:1 ({n_train} training finals, one query)")
    print(f"{'towels':26} {'all orders (ms)':>16} {'default (ms)':>13} {'ratio':>6} {'1 start (ms)':>13}")
    cases = {"1:1 (0.35-0.5 m)": (1.0, 1.0001), "1:1 to 1.4:1": (1.0, 1.4), "1.4:1 to 2:1": (1.4, 2.0)}
    for name, aspects in cases.items():
        rng = np.random.default_rng(7)
        training = np.stack([random_final(rng, aspects) for _ in range(n_train)])
        q = random_final(rng, aspects)
        t_all, t_auto, t_one = (
            median_time(lambda r=r, tr=training, q=q: min_icp_error(tr, q, restarts=r)) * 1e3
            for r in ("all", "auto", 1)
        )
        print(f"{name:26} {t_all:16.3f} {t_auto:13.3f} {t_all / t_auto:6.1f} {t_one:13.3f}")

    print(f"\n## Optimum kept over {queries} queries a case (1e-6 m, ICP's tolerance)")
    for name, aspects in cases.items():
        rng = np.random.default_rng(8)
        training = np.stack([random_final(rng, aspects) for _ in range(n_train)])
        qs = np.stack([random_final(rng, aspects) for _ in range(queries)])
        ref, _ = min_icp_errors(training, qs, restarts=100)
        every, _ = min_icp_errors(training, qs, restarts="all")
        auto, _ = min_icp_errors(training, qs)
        print(
            f"{name:26} 100-start optimum reached: all orders {np.mean(every <= ref + 1e-6):6.1%}, "
            f"default {np.mean(auto <= ref + 1e-6):6.1%}; default as good as all orders "
            f"{np.mean(auto <= every + 1e-6):6.1%} (bit for bit {np.mean(auto == every):6.1%}), "
            f"worst excess over all orders {1000 * np.max(auto - every):.3f} mm"
        )


def section_large(sizes: list[int]) -> None:
    """Large clouds: each method at its own default stopping rule, then all run to convergence
    (ours stops when the error no longer changes at all; the peers at 50 iterations)."""
    clouds = {}
    for n in sizes:
        rng = np.random.default_rng(n)
        u = rng.uniform(0, 1, (n, 2)) * [1.0, 0.6]
        cloud = np.column_stack([u, 0.05 * np.sin(6 * u[:, 0]) * np.cos(4 * u[:, 1])])
        truth = random_rigid(rng, max_angle=np.radians(3), max_shift=0.02)
        clouds[n] = (cloud, apply(truth, cloud) + rng.normal(0, 5e-4, cloud.shape))

    def ours(src, dst, exhaustive):
        r = icp(src, dst, restarts=1, tolerance=0.0 if exhaustive else 1e-6, max_iterations=50)
        return r.transform, r.iterations

    def o3d_run(src, dst, exhaustive):
        s = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src))
        t = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(dst))
        tol = 0.0 if exhaustive else 1e-6
        r = o3d.pipelines.registration.registration_icp(
            s,
            t,
            10.0,
            centroid_start(src, dst),
            o3d.pipelines.registration.TransformationEstimationPointToPoint(),
            o3d.pipelines.registration.ICPConvergenceCriteria(tol, tol, 50),
        )
        return np.asarray(r.transformation), None

    def sg_run(src, dst, exhaustive):
        s, t = small_gicp.PointCloud(src), small_gicp.PointCloud(dst)
        extra = {"rotation_epsilon": 0.0, "translation_epsilon": 0.0} if exhaustive else {}
        r = small_gicp.align(
            t,
            s,
            small_gicp.KdTree(t),
            init_T_target_source=centroid_start(src, dst),
            registration_type="ICP",
            max_correspondence_distance=10.0,
            num_threads=1,
            max_iterations=50,
            **extra,
        )
        return np.asarray(r.T_target_source), r.iterations

    methods = {
        "clothfold": ours,
        "Open3D 0.20 point-to-point": o3d_run if o3d is not None else None,
        "small_gicp ICP": sg_run if small_gicp is not None else None,
    }
    for exhaustive in (False, True):
        title = "run to convergence (peers: 50 iterations)" if exhaustive else "each at its default stopping rule"
        print(f"\n## Large clouds, 3 deg / 2 cm misalignment, 0.5 mm noise: {title}")
        print(f"{'method':30} " + " ".join(f"{f'{n} pts (ms)':>15} {'iters':>5} {'rmse (mm)':>10}" for n in sizes))
        for name, fn in methods.items():
            if fn is None:
                print(f"{name:30} not installed")
                continue
            cells = []
            for n in sizes:
                src, dst = clouds[n]
                t = median_time(
                    lambda fn=fn, src=src, dst=dst, ex=exhaustive: fn(src, dst, ex), min_time=1.0, min_runs=3
                )
                m, iters = fn(src, dst, exhaustive)
                d, _ = cKDTree(dst).query(apply(m, src))
                it = "-" if iters is None else str(iters)
                cells.append(f"{t * 1e3:15.1f} {it:>5} {1000 * np.sqrt(np.mean(d**2)):10.4f}")
            print(f"{name:30} " + " ".join(cells))

    if small_gicp is None:
        return
    print("\n## Large clouds at equal accuracy: clothfold's fewest iterations to small_gicp's default RMSE")
    header = ("size", "small_gicp (ms)", "rmse (mm)", "clothfold (ms)", "iters", "rmse (mm)")
    print(" ".join(f"{h:>{w}}" for h, w in zip(header, (8, 16, 10, 15, 6, 10), strict=True)))
    for n in sizes:
        src, dst = clouds[n]
        m, _ = sg_run(src, dst, False)
        d, _ = cKDTree(dst).query(apply(m, src))
        goal = float(np.sqrt(np.mean(d**2)))
        t_sg = median_time(lambda src=src, dst=dst: sg_run(src, dst, False), min_time=1.0, min_runs=3)
        for k in range(1, 51):
            r = icp(src, dst, restarts=1, tolerance=0.0, max_iterations=k)
            if r.rmse <= goal + 1e-9:
                break
        t_ours = median_time(
            lambda src=src, dst=dst, k=k: icp(src, dst, restarts=1, tolerance=0.0, max_iterations=k),
            min_time=1.0,
            min_runs=3,
        )
        print(f"{n:8d} {t_sg * 1e3:16.1f} {goal * 1e3:10.4f} {t_ours * 1e3:15.1f} {k:6d} {r.rmse * 1e3:10.4f}")


def reward_calls(case: str, restarts: str, calls: int = 5) -> None:
    """Only ``calls`` rewards of one case, for instruction counts under callgrind:
    ``valgrind --tool=callgrind --toggle-collect='*min_error*' python benches/registration_bench.py
    --calls CASE RESTARTS``. CASE is ``bench`` (the folded 0.6-1.0 x 0.3-0.55 m towel in any pose)
    or ``LO-HI`` (aspect ratios for :func:`random_final`); RESTARTS ``auto``, ``all`` or a count."""
    rng = np.random.default_rng(7)
    if case == "bench":

        def frame() -> np.ndarray:
            size = (rng.uniform(0.6, 1.0), rng.uniform(0.3, 0.55))
            t = folded_towel(*size, rng.uniform(0.25, 0.4), rng.uniform(0.5, 2.1))
            return apply(random_rigid(rng, max_shift=0.2), t) + rng.normal(0, 1e-3, t.shape)

    else:
        lo, hi = (float(v) for v in case.split("-"))

        def frame() -> np.ndarray:
            return random_final(rng, (lo, hi))

    training = np.stack([frame() for _ in range(80)])
    queries = [frame() for _ in range(calls)]
    r: int | str = int(restarts) if restarts.isdigit() else restarts
    for q in queries:
        min_icp_error(training, q, restarts=r)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer trials, smaller clouds")
    parser.add_argument("--calls", nargs=2, metavar=("CASE", "RESTARTS"), help="only 5 rewards (for callgrind)")
    args = parser.parse_args()
    if args.calls:
        reward_calls(*args.calls)
        return
    print("# Registration benchmark (single thread, medians)")
    if o3d is None:
        print(f"Open3D missing: {O3D_WHY}")
    if small_gicp is None:
        print(f"small_gicp missing: {SG_WHY}")
    section_small(60 if args.quick else 300)
    section_reward()
    section_square(20 if args.quick else 100)
    section_large([10_000] if args.quick else [10_000, 100_000])


if __name__ == "__main__":
    main()
