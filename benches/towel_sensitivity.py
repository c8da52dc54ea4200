"""Why the towel's reward moves so much with small changes of the action: the measurements
behind the README's diagnosis, on recorded demonstrations.

1. Tracking: the dual-WAM IK along demonstrated hand paths with the pinch held pointing down or
   position only, at the assumed joint-speed limits and at twice them: reachable share, slowed
   share, peak joint-speed demand over the limit, mean tracking error.
2. Observation: the reward of one action observed through independent captures against the
   simulator's exact markers.
3. The swing itself: the same action with a smooth perturbation of 1.7 micrometres and more:
   how far the final markers and the reward move (exact observation).
4. What drives it: the grippers' achieved paths replayed in the simulator alone (no robot
   body) with a 0.3 micrometre smooth perturbation, in the task's scene and with one part of
   the physics changed at a time (no table, a frictionless table, equal static and kinetic
   friction, no air, spring damping x50, self-collision off, the towel starting bowed 3 cm
   instead of flat), and the perturbation's growth over time in the bare cloth.

    python benches/towel_sensitivity.py --demos runs/demo/demos
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from clothfold.registration import reward
from clothfold.robot import Robot, wam_torso
from clothfold.robot.joint_trajectory import solve_trajectory
from clothfold.sim import Cloth, Grasp, Scene, SimState, simulate
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.learning import load_training_set
from clothfold.tasks.towel.rollout import RolloutConfig, action_hands, execute


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", required=True)
    parser.add_argument("--which", default="0,17,40,60", help="demonstrations to use")
    args = parser.parse_args()
    ts = load_training_set(args.demos)
    which = [int(k) for k in args.which.split(",") if int(k) < len(ts.names)]
    task = TowelTask()
    with Robot(wam_torso()) as robot:
        print("| orientation | joint speeds | reachable | slowed | peak speed / limit | mean error (cm) |")
        print("|---|---|---|---|---|---|")
        limits = robot._velocity.copy()
        for factor in (1.0, 2.0):
            robot._velocity = limits * factor
            for orientation in ("down", None):
                rows = []
                for i in which:
                    t, h = action_hands(ts.actions[i], task.frame_rate)
                    tr = solve_trajectory(robot, h, t, orientation=orientation, rng=np.random.default_rng(0))
                    rows.append((tr.reachable.mean(), tr.slowed.mean(), tr.speed_ratio.max(), tr.error.mean()))
                r = np.array(rows)
                print(
                    f"| {orientation or 'position only'} | {factor:g} x assumed | {r[:, 0].mean():.2f} | "
                    f"{r[:, 1].mean():.2f} | {r[:, 2].max():.1f} | {100 * r[:, 3].mean():.2f} |"
                )
        robot._velocity = limits

        print("\n| demonstration | exact reward | captured rewards (5 captures) | std | fold quality |")
        print("|---|---|---|---|---|")
        for i in which:
            a = ts.actions[i]
            ex = execute(task, robot, a, ts.finals, rng=np.random.default_rng(0), config=RolloutConfig(observe="exact"))
            cap = [execute(task, robot, a, ts.finals, rng=np.random.default_rng(s)).reward for s in range(5)]
            print(
                f"| {ts.names[i]} | {ex.reward:.4f} | {' '.join(f'{c:.4f}' for c in cap)} | "
                f"{np.std(cap, ddof=1):.4f} | {ex.fold_quality:.2f} |"
            )

        print("\n| demonstration | perturbation (max) | final markers moved (mm) | reward | fold quality |")
        print("|---|---|---|---|---|")
        for i in which[:2]:
            a = ts.actions[i].reshape(-1, 7)
            base = None
            for k, eps in enumerate((0.0, 1e-6, 1e-5, 1e-4, 1e-3)):
                d = np.zeros_like(a)
                d[:, 1:] = np.cumsum(eps * np.random.default_rng(k).standard_normal(a[:, 1:].shape), axis=0)
                d[:, 1:] /= np.sqrt(len(a))
                r = execute(
                    task, robot, a + d, ts.finals, rng=np.random.default_rng(0), config=RolloutConfig(observe="exact")
                )
                base = r if base is None else base
                moved = 1000 * np.abs(r.markers[-1] - base.markers[-1]).max()
                ach = np.abs(r.achieved - base.achieved).max() * 1e6
                print(f"| {ts.names[i]} | {ach:.1f} um | {moved:.1f} | {r.reward:.4f} | {r.fold_quality:.2f} |")

        physics_sources(task, robot, ts, which[:3])


def _variants(task: TowelTask) -> dict[str, tuple[Cloth, Scene, SimState | None]]:
    cloth, scene = task.cloth(), task.scene()
    assert scene.table is not None
    p = cloth.positions
    u = (p[:, 1] - p[:, 1].min()) / np.ptp(p[:, 1])
    v = (p[:, 2].max() - p[:, 2]) / np.ptp(p[:, 2])
    bowed = p.copy()
    bowed[:, 0] += 0.03 * np.sin(np.pi * u) * np.sqrt(v)
    damped = cloth.with_material(replace(cloth.material, damping_time=50 * cloth.material.damping_time))
    return {
        "task's scene": (cloth, scene, None),
        "no table": (cloth, replace(scene, table=None), None),
        "frictionless table": (
            cloth,
            replace(scene, table=replace(scene.table, friction=0.0, kinetic_friction=0.0)),
            None,
        ),
        "static = kinetic friction": (
            cloth,
            replace(scene, table=replace(scene.table, friction=scene.table.kinetic_friction)),
            None,
        ),
        "no air": (cloth, replace(scene, air=None), None),
        "spring damping x50": (damped, scene, None),
        "self-collision off": (cloth, replace(scene, self_collision=False), None),
        "starts bowed 3 cm": (cloth, scene, SimState(bowed, np.zeros_like(bowed))),
    }


def physics_sources(task: TowelTask, robot: Robot, ts, which: list[int], eps: float = 3e-7) -> None:
    """Section 4: the final markers' change under a smooth ``eps`` perturbation of the grippers'
    achieved paths, per variant of the physics, and its growth in time in the bare cloth."""
    paths = []
    for i in which:
        t, h = action_hands(ts.actions[i], task.frame_rate)
        tr = solve_trajectory(robot, h, t, orientation=None, rng=np.random.default_rng(0))
        cloth = task.cloth()
        path = tr.achieved - tr.achieved[0] + cloth.positions[task.held]
        d = np.cumsum(np.random.default_rng(1).standard_normal(path.shape), axis=0)
        paths.append((path, eps * d / np.abs(d).max(), float(t[-1])))

    def run(cloth: Cloth, scene: Scene, state: SimState | None, path, duration):
        grasp = Grasp(particles=task.held, path=path)
        return simulate(cloth, scene, [grasp], duration=duration, record=("markers",), state=state)

    names = [ts.names[i] for i in which]
    print(
        f"\n| physics ({eps * 1e6:.1f} um perturbation) | "
        + " | ".join(f"{n}: markers moved (mm), reward change" for n in names)
        + " |"
    )
    print("|---|" + "---|" * len(names))
    for label, (cloth, scene, state) in _variants(task).items():
        cells = []
        for path, d, duration in paths:
            a, b = run(cloth, scene, state, path, duration), run(cloth, scene, state, path + d, duration)
            moved = 1000 * np.abs(a.markers[-1] - b.markers[-1]).max()
            dr = reward(ts.finals, b.markers[-1]) - reward(ts.finals, a.markers[-1])
            cells.append(f"{moved:.1f}, {dr:+.4f}")
        print(f"| {label} | " + " | ".join(cells) + " |")

    bare = Scene(table=None, air=None, self_collision=False)
    path, d, duration = paths[0]
    cloth = task.cloth()
    a, b = run(cloth, bare, None, path, duration), run(cloth, bare, None, path + d, duration)
    gap = 1e3 * np.abs(a.markers - b.markers).max(axis=(1, 2))
    frames = [k for k in (0, 30, 45, 60, 75, 90, 120, 240, len(gap) - 1) if k < len(gap)]
    print(f"\nbare cloth (no table, air or self-collision), {names[0]}: largest marker change (mm) by frame")
    print(" ".join(f"{k}:{gap[k]:.3g}" for k in frames))


if __name__ == "__main__":
    main()
