"""Why the towel's reward moves so much with small changes of the action: the measurements
behind the README's diagnosis, on recorded demonstrations.

1. Tracking: the dual-WAM IK along demonstrated hand paths with the pinch held pointing down or
   position only, at the assumed joint-speed limits and at twice them: reachable share, slowed
   share, peak joint-speed demand over the limit, mean tracking error.
2. Observation: the reward of one action observed through independent captures against the
   simulator's exact markers.
3. The swing itself: the same action with a smooth perturbation of 1.7 micrometres and more:
   how far the final markers and the reward move (exact observation).

    python benches/towel_sensitivity.py --demos runs/demo/demos
"""

from __future__ import annotations

import argparse

import numpy as np

from clothfold.robot import Robot, wam_torso
from clothfold.robot.trajectory import solve_trajectory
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


if __name__ == "__main__":
    main()
