"""Two grippers swing a hand towel onto a table (the towel paper's momentum fold, simulated).

The towel hangs from two corners of a long edge, is swung back and then forward and down over
the table, and let go. Writes an animated GIF and a PNG strip of frames, and prints the final
fraction of the towel lying flat on the table as its last line.

Usage: ``python examples/sim/swing_towel.py [--out DIR] [--frames-every K]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from clothfold.sim import Air, Grasp, Scene, Table, simulate, towel

RATE = 120.0
TOP = 0.75
EXTENT = (-0.6, 0.6, 0.0, 0.8)


def gripper_paths(start: np.ndarray, duration: float) -> np.ndarray:
    """(T, 2, 3): back-swing, then forward and down over the table, then hold."""
    t = np.arange(round(duration * RATE) + 1) / RATE
    y = np.interp(t, [0.0, 0.35, 1.1, 1.6], [0.0, -0.15, 0.75, 0.85])
    z = np.interp(t, [0.0, 0.35, 1.1, 1.6], [0.0, 0.05, -0.17, -0.2])
    path = np.repeat(start[None], len(t), axis=0)
    path[:, :, 1] += y[:, None]
    path[:, :, 2] += z[:, None]
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("examples/sim/out"))
    parser.add_argument("--frames-every", type=int, default=6, help="GIF frame stride (of 120 Hz frames)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    nx, ny = 28, 16
    cloth = towel(nx, ny, plane="xz", origin=(0.0, -0.35, 1.05 - 0.25))
    corners = [nx * (ny - 1), nx * ny - 1]  # the top edge's two corners
    path = gripper_paths(cloth.positions[corners], 1.6)
    grasp = Grasp(particles=corners, path=path, release=1.6)
    scene = Scene(
        table=Table(top=TOP, friction=0.6, kinetic_friction=0.5, extent=EXTENT), air=Air(), self_collision=True
    )
    result = simulate(
        cloth, scene, [grasp], duration=3.0, frame_rate=RATE, substeps=16, record=("markers", "positions")
    )
    x = result.positions
    assert x is not None

    final = x[-1]
    radius = cloth.material.thickness / 2
    on = (
        (np.abs(final[:, 2] - (TOP + radius)) < 0.01)
        & (final[:, 0] > EXTENT[0])
        & (final[:, 0] < EXTENT[1])
        & (final[:, 1] > EXTENT[2])
        & (final[:, 1] < EXTENT[3])
    )
    fraction = float(np.average(on, weights=cloth.masses))

    tri = cloth.triangles

    def draw(ax: plt.Axes, frame: int) -> None:
        ax.cla()
        p = x[frame]
        ax.plot_trisurf(p[:, 0], p[:, 1], p[:, 2], triangles=tri, color="tab:orange", linewidth=0, alpha=0.9)
        ax.plot(*result.markers[frame].T, "k.", ms=3)
        ex = [EXTENT[0], EXTENT[1], EXTENT[1], EXTENT[0], EXTENT[0]]
        ey = [EXTENT[2], EXTENT[2], EXTENT[3], EXTENT[3], EXTENT[2]]
        ax.plot(ex, ey, [TOP] * 5, color="tab:brown")
        ax.set(xlim=(-0.6, 0.6), ylim=(-0.7, 0.9), zlim=(0.5, 1.2), title=f"t = {result.times[frame]:.2f} s")
        ax.set_box_aspect((1.2, 1.6, 0.7))
        ax.view_init(elev=18, azim=-20)

    fig = plt.figure(figsize=(5, 4))
    ax = fig.add_subplot(projection="3d")
    frames = list(range(0, len(result.times), args.frames_every))
    FuncAnimation(fig, lambda k: draw(ax, k), frames=frames).save(
        args.out / "swing_towel.gif", writer=PillowWriter(fps=int(RATE / args.frames_every))
    )
    plt.close(fig)

    strip = np.linspace(0, len(result.times) - 1, 6).round().astype(int)
    fig = plt.figure(figsize=(18, 3.4))
    for k, frame in enumerate(strip):
        draw(fig.add_subplot(1, 6, k + 1, projection="3d"), int(frame))
    fig.savefig(args.out / "swing_towel_strip.png", dpi=90, bbox_inches="tight")
    plt.close(fig)

    print(
        f"frames={len(result.times)} max_strain={result.stats.max_strain:.3f} wall_time={result.stats.wall_time:.2f}s"
    )
    print(f"fraction_on_table={fraction:.3f}")


if __name__ == "__main__":
    main()
