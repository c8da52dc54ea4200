"""Align two noisy captures of the same towel's final frame and score them with the paper's reward.

A 0.9 x 0.5 m towel carries 28 markers around its edges (9 and 5 segments a side, corners
included), its far third lifted up as at the end of a momentum fold. The second frame is the
first moved by a rigid motion (turned 160 degrees) with 1 mm of capture noise on both. Plain
ICP from the centroid-aligned start is compared with the default restarts, and with the
labelled-marker method, which needs no correspondence search.

Run: python examples/registration/align_towel.py
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from clothfold.registration import icp, min_icp_error, reward, ring_permutations
from clothfold.testing import TOWEL_CORNERS, folded_towel


def main() -> None:
    rng = np.random.default_rng(7)
    towel = folded_towel(fold=0.35, angle=np.radians(70))
    truth = Rotation.from_rotvec(np.radians(160) * np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93]))
    moved = truth.apply(towel) + [0.2, -0.1, 0.05]
    first = towel + rng.normal(0.0, 0.001, towel.shape)
    second = moved + rng.normal(0.0, 0.001, towel.shape)

    plain = icp(first, second, restarts=1)
    auto = icp(first, second)
    labelled, _ = min_icp_error(
        first[None], second, method="labelled", permutations=ring_permutations(28, TOWEL_CORNERS)
    )
    angle = np.degrees((Rotation.from_matrix(auto.transform[:3, :3]) * truth.inv()).magnitude())
    print(f"plain ICP   mean error {plain.mean_error * 1000:7.2f} mm  ({plain.iterations} iterations)")
    print(f"restart ICP mean error {auto.mean_error * 1000:7.2f} mm  (start {auto.start}, {angle:.2f} deg off)")
    print(f"labelled    mean error {labelled * 1000:7.2f} mm")
    print(f"reward {reward(first[None], second):.4f} (plain-ICP reward {np.exp(-plain.mean_error * 10):.4f})")


if __name__ == "__main__":
    main()
