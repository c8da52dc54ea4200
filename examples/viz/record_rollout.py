"""Record a towel rollout for the rerun viewer and as a 1280 × 720 video.

One swing is drawn from the synthetic demonstrator's family (seed 2011) and simulated as the
person did it; its hands' path, as a fixed-length action θ, is then executed by the dual-WAM
torso (IK, the towel held at the grippers' achieved paths, table and links colliding, observed
through the simulated capture) and rewarded against the person's own final markers. Both go
into one rerun recording (``rollout.rrd``: the demonstration and the rollout, one after the
other on ``run_time``); the rollout and the scripted finishing motion go into the video
(``rollout.mp4``, or ``rollout.gif`` where ffmpeg is missing).

Run: python examples/viz/record_rollout.py [--out-dir viz_out] [--fps 24] [--width 1280 --height 720]
Open: rerun viz_out/rollout.rrd
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from clothfold.robot import Robot, wam_torso
from clothfold.tasks.towel.demo_video import write_demo_video
from clothfold.tasks.towel.demonstrator import SwingFamily, TowelTask, simulate_swings
from clothfold.tasks.towel.finishing import finish_fold
from clothfold.tasks.towel.rollout import execute
from clothfold.tasks.towel.viz_replay import log_rollout, table_primitive
from clothfold.trajectory import to_fixed
from clothfold.viz import Replay, RunRecorder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("viz_out"))
    parser.add_argument("--fps", type=float, default=24.0)
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=720)
    args = parser.parse_args()
    rng = np.random.default_rng(2011)
    task = TowelTask()
    cloth = task.cloth()
    times, hands = SwingFamily().sample(rng).hands(cloth.positions[task.held], task.frame_rate)
    (person,) = simulate_swings(task, [hands])
    assert person.positions is not None
    action = to_fixed(times, hands)
    finals = person.markers[-1:]
    demo = Replay(
        "demonstration",
        times,
        triangles=cloth.triangles,
        positions=person.positions,
        markers=person.markers,
        targets=hands,
        obstacles=(table_primitive(task),),
        values={"fold_quality": task.quality(cloth, person.positions[-1])},
    )
    out = args.out_dir
    with Robot(wam_torso()) as robot:
        rollout = execute(task, robot, action, finals, rng=rng)
        with RunRecorder(out / "rollout.rrd") as rec:
            rec.episode(demo, **demo.values)
            log_rollout(rec, rollout, task=task, robot=robot, phase="robot")
        finish = finish_fold(task, rollout.final_state, rollout.final_positions)
        video = write_demo_video(
            rollout, finish, out / "rollout.mp4", task=task, robot=robot, size=(args.width, args.height), fps=args.fps
        )
    print(
        f"record_rollout: {rollout.times.size} frames, reward {rollout.reward:.3f}, fold quality "
        f"{rollout.fold_quality:.3f} (person {demo.values['fold_quality']:.3f}), fold error after finishing "
        f"{1e3 * finish.fold_error:.1f} mm; wrote {rec.path.name} (2 episodes) and {video.path.name} "
        f"({video.frames} frames, {video.size[0]}x{video.size[1]})"
    )


if __name__ == "__main__":
    main()
