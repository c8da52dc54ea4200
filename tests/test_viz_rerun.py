"""Rerun recordings of replays, read back through rerun's own chunk API (``rerun.chunk``):
entity paths, frame counts on the ``time`` timeline, values, and the run recorder's timelines."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clothfold.cli.view import kind_of, view
from clothfold.exceptions import ClothfoldError, InvalidArgumentError, ShapeError
from clothfold.mocap import METHOD_NAMES, Recording, write_c3d
from clothfold.robot import Robot, wam_torso
from clothfold.tasks.towel.demonstrator import TowelTask
from clothfold.tasks.towel.rollout import execute
from clothfold.tasks.towel.viz_replay import load_c3d, replay_rollout
from clothfold.viz import Replay, RunRecorder, log_replay
from clothfold.viz.primitives import compose_poses, primitive_mesh

rr = pytest.importorskip("rerun", reason="rerun-sdk is not installed (pip install 'clothfold[viz]')")
from rerun.chunk import RrdReader  # noqa: E402

SMALL = TowelTask(nx=9, ny=6, min_quality=0.0)


def short_action(task: TowelTask, duration: float = 0.4) -> np.ndarray:
    """A 150-frame action lifting both held corners 5 cm forward and up and back."""
    held = task.cloth().positions[task.held]
    t = np.linspace(0.0, duration, 150)
    action = np.zeros((150, 7))
    action[:, 0] = t
    for h in range(2):
        action[:, 1 + 3 * h : 4 + 3 * h] = held[h] + np.outer(np.sin(np.pi * t / duration), [0.05, 0.0, 0.05])
    return action


@pytest.fixture(scope="module")
def rollout_replay():
    finals = np.random.default_rng(1).normal(size=(2, 28, 3)) * 0.2 + [0.5, 0.0, 0.8]
    with Robot(wam_torso()) as robot:
        r = execute(SMALL, robot, short_action(SMALL), finals, rng=np.random.default_rng(0))
        return r, replay_rollout(r, task=SMALL, robot=robot, name="short rollout"), list(robot.link_names)


def read_back(path: Path) -> tuple[dict[str, int], dict[str, list]]:
    """Per entity: rows on the ``time`` timeline (temporal), and the chunks' record batches."""
    rows: dict[str, int] = defaultdict(int)
    batches: dict[str, list] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        entity = chunk.entity_path.lstrip("/")
        batches[entity].append(chunk.to_record_batch())
        if "time" in chunk.timeline_names:
            rows[entity] += chunk.num_rows
    return dict(rows), dict(batches)


def column(batches: list, name: str) -> list:
    """Every non-null value of component column ``name`` across an entity's batches, by time."""
    out = []
    for b in batches:
        if name in b.schema.names:
            times = b.column("time").cast("int64").to_pylist() if "time" in b.schema.names else [None] * b.num_rows
            out += [(t, v) for t, v in zip(times, b.column(name).to_pylist(), strict=True) if v is not None]
    return [v for _, v in sorted(out, key=lambda tv: -1 if tv[0] is None else tv[0])]


def test_rollout_recording_holds_every_entity_and_frame(rollout_replay, tmp_path):
    r, replay, links = rollout_replay
    with RunRecorder(tmp_path / "one.rrd") as rec:
        log_replay(rec.stream, replay)
    rows, batches = read_back(tmp_path / "one.rrd")
    assert not any("log_time" in b.schema.names for bs in batches.values() for b in bs)  # no wall clock
    t = replay.n_frames
    assert t == r.times.size > 40
    for entity in (
        "world/cloth",
        "world/markers/true",
        "world/markers/captured",
        "world/markers/ghosts",
        "world/markers/cleaned",
        "world/markers/gaps",
        "world/grippers/targets/now",
        "world/grippers/achieved/now",
        "world/series/ik_error_left_m",
        "world/series/ik_error_right_m",
    ):
        assert rows[entity] == t, entity
    for link in links:
        assert rows[f"world/robot/{link}"] == t, link
    for static in ("world/obstacles/table", "world/robot/left_link3/left_link3", "world/summary"):
        assert static in batches and static not in rows, static
    # The mesh read back is the simulated cloth (float32), frame by frame, on the time in ns.
    verts = column(batches["world/cloth"], "Mesh3D:vertex_positions")
    assert len(verts) == t
    np.testing.assert_allclose(np.array(verts[-1]), r.positions[-1], atol=1e-6)
    times = sorted(
        v
        for b in batches["world/cloth"]
        if "time" in b.schema.names
        for v in b.column("time").cast("int64").to_pylist()
    )
    np.testing.assert_allclose(times, r.times * 1e9, rtol=0, atol=1)  # whole nanoseconds
    # A link frame's transform is its pose; the IK error series is the trajectory's.
    k = links.index("right_link4")
    tr = column(batches["world/robot/right_link4"], "Transform3D:translation")
    np.testing.assert_allclose(np.array(tr)[:, 0], r.trajectory.link_poses[:, k, :3], atol=1e-6)
    err = column(batches["world/series/ik_error_left_m"], "Scalars:scalars")
    np.testing.assert_allclose(np.ravel(err), r.trajectory.error[:, 0])
    text = column(batches["world/summary"], "TextDocument:text")[0][0]
    assert "reward" in text and f"{r.reward:.6g}" in text


def test_captured_ghosts_and_gaps_match_the_cleaning(rollout_replay):
    _, replay, _ = rollout_replay
    assert replay.captured is not None and replay.ghosts is not None and replay.filled is not None
    # ghosts are raw points no cleaned marker came from; every present cleaned marker but the
    # rebuilt ones came from a raw point, so raw points = ghosts + observed samples, per frame.
    present = np.isfinite(replay.captured).all(axis=2)
    observed = (replay.filled == METHOD_NAMES.index("observed")).sum(axis=1)
    np.testing.assert_array_equal(present.sum(axis=1), replay.ghosts.sum(axis=1) + observed)
    assert replay.ghosts.any() and (replay.filled > 0).any()


def test_run_recorder_places_episodes_one_after_another(rollout_replay, tmp_path):
    _, replay, _ = rollout_replay
    with RunRecorder(tmp_path / "run.rrd") as rec:
        assert rec.episode(replay, reward=0.25, fold_quality=0.5) == 0
        assert rec.result(reward=0.75) == 1
        assert rec.episode(replay, reward=0.5) == 2
    rows, batches = read_back(tmp_path / "run.rrd")
    assert rows["episodes/000/cloth"] == rows["episodes/002/cloth"] == replay.n_frames + 1  # + the fixed row
    assert "episodes/001/cloth" not in rows
    assert column(batches["run/reward"], "Scalars:scalars") == [[0.25], [0.75], [0.5]]
    starts = []
    for b in batches["episodes/002/cloth"]:
        if "run_time" in b.schema.names:
            starts += b.column("run_time").cast("int64").to_pylist()
    step = 1.0 / (replay.n_frames - 1)
    assert min(starts) == round((replay.duration + step) * 1e9)
    assert any("Clear:is_recursive" in b.schema.names for b in batches["episodes/000"])
    with pytest.raises(ClothfoldError, match="closed"):
        rec.episode(replay)


def test_rollouts_logged_as_a_run_goes(tmp_path):
    from clothfold.tasks.towel.viz_replay import log_rollout

    finals = np.random.default_rng(1).normal(size=(2, 28, 3)) * 0.2 + [0.5, 0.0, 0.8]
    with Robot(wam_torso()) as robot, RunRecorder(tmp_path / "live.rrd") as rec:
        rewards = []
        for k, duration in enumerate((0.3, 0.4)):
            r = execute(SMALL, robot, short_action(SMALL, duration), finals, rng=np.random.default_rng(k))
            assert log_rollout(rec, r, task=SMALL, robot=robot, phase="explore", capture_seed=None) == k
            rewards.append([r.reward])
    rows, batches = read_back(tmp_path / "live.rrd")
    assert column(batches["run/reward"], "Scalars:scalars") == rewards
    assert rows["episodes/001/cloth"] == round(0.4 * SMALL.frame_rate) + 1 + 1
    assert "episodes/001/markers/captured" not in batches
    assert "explore rollout 1" in column(batches["episodes/001/summary"], "TextDocument:text")[0][0]


def test_view_command_wires_into_a_parser(rollout_replay, tmp_path, capsys):
    import argparse

    from clothfold.cli.view import add_rerun_argument, add_view_command

    r, _, _ = rollout_replay
    write_c3d(tmp_path / "take.c3d", Recording(r.times, r.markers))
    parser = argparse.ArgumentParser(prog="clothfold")
    add_view_command(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["view", str(tmp_path / "take.c3d"), "--out", str(tmp_path / "out.rrd")])
    assert args.func(args) == 0
    assert "out.rrd" in capsys.readouterr().out and (tmp_path / "out.rrd").stat().st_size > 0
    bad = parser.parse_args(["view", str(tmp_path / "take.c3d"), "--episodes", "one"])
    with pytest.raises(InvalidArgumentError, match="episodes"):
        bad.func(bad)
    learn = argparse.ArgumentParser()
    add_rerun_argument(learn)
    assert learn.parse_args(["--rerun", "x.rrd"]).rerun == Path("x.rrd")


def test_view_of_a_c3d_capture(rollout_replay, tmp_path):
    r, _, _ = rollout_replay
    from clothfold.mocap.capture import capture
    from clothfold.tasks.towel.demonstrator import TOWEL_CAPTURE

    cap = capture(r.times, r.markers, vertices=r.positions, triangles=SMALL.cloth().triangles, config=TOWEL_CAPTURE,
                  rng=np.random.default_rng(3))  # fmt: skip
    write_c3d(tmp_path / "take.c3d", cap.recording)
    assert kind_of(tmp_path / "take.c3d") == "capture"
    out = view(tmp_path / "take.c3d")
    assert out == tmp_path / "take.rrd"
    rows, _ = read_back(out)
    frames = load_c3d(tmp_path / "take.c3d").n_frames
    assert rows["world/markers/captured"] == rows["world/markers/cleaned"] == frames == r.times.size
    assert "world/cloth" not in rows


def test_bad_input_is_named(rollout_replay, tmp_path):
    _, replay, _ = rollout_replay
    with pytest.raises(InvalidArgumentError, match="path"):
        view(tmp_path)  # an empty directory
    with pytest.raises(InvalidArgumentError, match="path"):
        RunRecorder(tmp_path / "run.txt")
    with pytest.raises(InvalidArgumentError, match="replay"):
        log_replay(None, "not a replay")  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match="markers"):
        Replay("x", replay.times, markers=np.zeros((3, 28, 3)))
    with pytest.raises(InvalidArgumentError, match="times"):
        Replay("x", np.array([0.0, 0.0, 1.0]))
    with pytest.raises(InvalidArgumentError, match="triangles"):
        Replay("x", replay.times, positions=replay.positions)
    with RunRecorder(tmp_path / "r.rrd") as rec, pytest.raises(InvalidArgumentError, match="reward"):
        rec.result(reward=float("nan"))


@settings(max_examples=15, deadline=None)
@given(
    kind=st.sampled_from(["capsule", "sphere", "box"]),
    a=st.floats(0.01, 0.5),
    b=st.floats(0.01, 0.5),
    c=st.floats(0.01, 0.5),
)
def test_primitive_meshes_are_closed_outward_and_converge(kind, a, b, c):
    size = {"capsule": (a, b), "sphere": (a,), "box": (a, b, c)}[kind]
    exact = {"capsule": np.pi * a * a * b + 4 / 3 * np.pi * a**3, "sphere": 4 / 3 * np.pi * a**3, "box": 8 * a * b * c}
    v, tri = primitive_mesh(kind, size, segments=96, max_edge=0.1)
    p = v[tri]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6  # > 0: faces point out
    # an inscribed polygon of n sides holds (n / 2π) sin(2π / n) of the disc: 0.9993 for n = 96
    assert exact[kind] * 0.995 <= volume <= exact[kind] * (1 + 1e-9)
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    assert np.all(np.isfinite(v)) and len(np.unique(edges, axis=0)) > 0


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=14, max_size=14))
def test_compose_poses_is_the_matrix_product(values):
    from scipy.spatial.transform import Rotation

    q = np.asarray(values[3:7]) + [0, 0, 0, 2.0]
    loc_q = np.asarray(values[10:14]) + [0, 0, 0, 2.0]
    frame = np.concatenate([values[:3], q / np.linalg.norm(q)])
    local = np.concatenate([values[7:10], loc_q / np.linalg.norm(loc_q)])
    world = compose_poses(frame, local)

    def matrix(pose):
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = Rotation.from_quat(pose[3:]).as_matrix(), pose[:3]
        return m

    np.testing.assert_allclose(matrix(world), matrix(frame) @ matrix(local), atol=1e-12)


@pytest.fixture(scope="module")
def towel_run(tmp_path_factory):
    """Two recorded demonstrations of the small towel and an exploration run over them, the
    rollouts observed exactly (so the stored observation is the simulator's markers)."""
    from clothfold.tasks.towel.learning import LearnConfig, learn, load_training_set
    from clothfold.tasks.towel.record import record_demonstrations
    from clothfold.tasks.towel.rollout import RolloutConfig

    root = tmp_path_factory.mktemp("towel")
    record_demonstrations(root / "demos", 2, seed=0, task=SMALL, progress=False)
    config = LearnConfig(method="explore", clusters=2, task=SMALL, rollout=RolloutConfig(observe="exact"))
    learn(load_training_set(root / "demos"), seed=0, out=root / "run", config=config)
    return root


def test_view_of_a_towel_run_replays_its_rollouts_exactly(towel_run):
    from clothfold.tasks.towel.viz_replay import load_rollout
    from clothfold.trajectory import to_fixed

    run = towel_run / "run"
    summary = json.loads((run / "summary.json").read_text())
    for k in range(len(summary["rollouts"])):
        replay = load_rollout(run, k, task=SMALL)
        stored = np.load(run / f"rollout_{k:03d}.npz")["observation"]
        assert replay.markers is not None
        np.testing.assert_array_equal(to_fixed(replay.times, replay.markers), stored)  # bit for bit
        assert replay.values["replayed_fold_quality"] == summary["rollouts"][k]["fold_quality"]
    out = view(run, task=SMALL)
    rows, batches = read_back(out)
    assert rows["world/cloth"] == rows["world/robot/left_link4"] > 100
    rewards = [[r["reward"]] for r in summary["rollouts"]]
    assert column(batches["run/reward"], "Scalars:scalars") == rewards
    every = view(run, run / "all.rrd", episodes="all", task=SMALL)
    rows, batches = read_back(every)
    assert column(batches["run/reward"], "Scalars:scalars") == rewards  # once per rollout
    steps = sorted(v for b in batches["run/reward"] for v in b.column("episode").to_pylist())
    assert steps == list(range(len(rewards)))
    for k in range(len(rewards)):
        n = np.load(run / f"rollout_{k:03d}.npz")["achieved"].shape[0]
        assert rows[f"episodes/{k:03d}/cloth"] == n + 1


def test_view_of_demonstrations(towel_run):
    from clothfold.tasks.towel.viz_replay import load_demonstration

    demos = towel_run / "demos"
    replay = load_demonstration(demos / "demo_001.c3d", task=SMALL)
    truth = np.load(demos / "demo_001.npz")["truth"]
    assert replay.markers is not None
    np.testing.assert_array_equal(replay.markers, truth)
    out = view(demos, towel_run / "demos.rrd", episodes=[0, 1], task=SMALL)
    rows, _ = read_back(out)
    for k in (0, 1):
        n = np.load(demos / f"demo_{k:03d}.npz")["times"].size
        assert rows[f"episodes/{k:03d}/cloth"] == rows[f"episodes/{k:03d}/markers/captured"] == n + 1
    with pytest.raises(InvalidArgumentError, match="episodes"):
        view(demos, episodes=[5], task=SMALL)


def test_shirt_episode_replay_records_the_shirt(tmp_path):
    from clothfold.tasks.shirt.task import default_task, teacher_controls
    from clothfold.tasks.shirt.viz_replay import replay_shirt_episode

    task = default_task()
    replay = replay_shirt_episode(task, teacher_controls(task.config)[:1])
    assert replay.series["tracked_marker_to_goal_m"][-1] == pytest.approx(replay.values["E_m"], abs=1e-12)
    with RunRecorder(tmp_path / "shirt.rrd") as rec:
        log_replay(rec.stream, replay)
    rows, batches = read_back(tmp_path / "shirt.rrd")
    assert rows["world/cloth"] == replay.n_frames
    assert "world/obstacles/chest_pad" in batches
    with pytest.raises(InvalidArgumentError, match="controls"):
        replay_shirt_episode(task, np.zeros((1, 3)))
    # A run directory as `clothfold shirt learn` writes it: its last episode is played again.
    run = tmp_path / "pilco-0"
    run.mkdir()
    c = task.config
    summary = {
        "method": "pilco",
        "episodes": 3,
        "E_m": [0.3, 0.2, replay.values["E_m"]],
        "final_E_m": replay.values["E_m"],
        "final_controls": teacher_controls(c)[:1].tolist(),
        "settings": {"task": {"n_moves": c.n_moves, "step_seconds": c.step_seconds, "grid_step": c.grid_step}},
    }
    (run / "summary.json").write_text(json.dumps(summary))
    rows, batches = read_back(view(run))
    assert rows["world/cloth"] == replay.n_frames
    assert column(batches["run/E_m"], "Scalars:scalars") == [[e] for e in summary["E_m"]]
    assert f"E_m {replay.values['E_m']:.4f} m" in column(batches["world/summary"], "TextDocument:text")[0][0]
