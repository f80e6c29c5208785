#!/usr/bin/env python3
"""The exact slit reference (scripts/derive/slit_reference.py) and its fixtures
(tests/data/slit_reference.txt), quickly (issue 16 stage 1; the C rung rpy-slit will read them).

Oracles:
  - issue 16's table of one-bead self mobilities (h = 3, 6, 10 d; z = a, 2a, H/4, H/2), 1e-6,
    recomputed by the generator (so a broken generator fails here), and its stresslet lags of a
    free bead in shear (-0.042834 at h = 3 d, z = 2a; -0.037296; -0.010401; 0 on the midplane);
  - doc/hydrodynamics.md 3.3 (exact two-wall RPY, h = 50 d) at z = 0.55 and 5 d, 1e-7;
  - the fixtures: the grid h = 2.5, 3, 5, 6, 10, 50 is complete, four entries re-evaluated
    (1e-12 of mu0), the mirror symmetry of the pair at z0 = H - z, and the Hele-Shaw far field
    M = 3 w_i w_j (2 rho^ rho^ - I)/(2 pi eta H^3 rho^2), w = z(H - z) - a^2/3, of the rho = 6H
    pairs, 1e-6 relative;
  - one wall (the generator's bottom reflection alone) against fibflow's rpy-wall1 (`fibflow
    mobility`, self and pair blocks), 1e-9 of mu0, when $FIBFLOW or build/release/fibflow exists.
Prints "test_slit_reference: N passed, M failed"."""

import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "scripts", "derive"))
from scripttest import Checks  # noqa: E402
import slit_reference as S  # noqa: E402

check = Checks("test_slit_reference")


def main():
    for H, vals in S.TABLE.items():
        for z, (p, q) in zip(S.table_heights(H), vals):
            mp_, mq = S.self_mobility(H, z)
            err = max(abs(mp_ - p), abs(mq - q))
            check(err < 1e-6, "h = %g z = %g: %.7f %.7f, issue 16's table %.6f %.6f" % (H, z, mp_, mq, p, q))
    for z, p, q in (S.DOC_H50[0], S.DOC_H50[4]):
        mp_, mq = S.self_mobility(50.0, z)
        check(max(abs(mp_ - p), abs(mq - q)) < 1e-7,
              "h = 50 z = %g: %.8f %.8f, doc/hydrodynamics.md 3.3 %.7f %.7f" % (z, mp_, mq, p, q))

    for H, z, want in S.LAG:
        got = S.stresslet_lag(H, z)
        check(abs(got - want) < 1e-6, "stresslet lag h = %g z = %g: %.7f, issue 16's %.6f" % (H, z, got, want))

    selfs, pairs, lags = S.read_fixtures()
    check(len(lags) == len(selfs), "fixtures hold a lag per self entry")
    H, z, v = lags[len(lags) // 2]
    check(abs(S.stresslet_lag(H, z) - v) < 1e-12, "fixture lag h = %g z = %g re-evaluated" % (H, z))
    grid = {(H, z) for H, z, _, _ in selfs}
    check(grid == set(S.self_grid()) and {H for H, _ in grid} == {2.5, 3.0, 5.0, 6.0, 10.0, 50.0},
          "fixture self grid (%d entries) is the generator's" % len(selfs))
    for H, z, p, q in (selfs[0], selfs[-1]):
        mp_, mq = S.self_mobility(H, z)
        check(max(abs(mp_ - p), abs(mq - q)) < 1e-12, "fixture self h = %g z = %g re-evaluated" % (H, z))
    far = [pr for pr in pairs if abs(np.hypot(*(pr[1] - pr[2])[:2]) - 6 * pr[0]) < 1e-6]
    check(len(far) >= 2, "fixtures hold rho = 6H pairs")
    for H, rt, rs, M in (pairs[2], far[0]):
        e = np.abs(S.block(H, rt, rs) / S.MU0 - M).max()
        check(e < 1e-12, "fixture pair h = %g rho = %.3g re-evaluated: %.1e" % (H, np.hypot(*(rt - rs)[:2]), e))
    for H, rt, rs, M in far:
        d = (rt - rs)[:2]
        rho = np.hypot(*d)
        e2 = d / rho
        wi, wj = rt[2] * (H - rt[2]) - S.A ** 2 / 3, rs[2] * (H - rs[2]) - S.A ** 2 / 3
        hs = 3 * wi * wj * (2 * np.outer(e2, e2) - np.eye(2)) / (2 * math.pi * S.ETA * H ** 3 * rho ** 2) / S.MU0
        err = max(np.abs(M[:2, :2] - hs).max(), np.abs(M[:2, 2]).max(), np.abs(M[2]).max()) / np.abs(hs).max()
        check(err < 1e-6, "fixture pair h = %g rho = 6H: Hele-Shaw, relative %.1e" % (H, err))
    mirror = [pr for pr in pairs if abs(pr[1][2] + pr[2][2] - pr[0]) < 1e-12 and pr[1][2] != pr[2][2]]
    for H, rt, rs, M in mirror:
        # z -> H - z swaps the two heights here: P M(rt <- rs) P is the block from (x_rs, z_rt) to
        # (x_rt, z_rs), i.e. by reciprocity the transpose of the block at separation -d, heights kept
        P = np.diag([1.0, 1.0, -1.0])
        d = rt - rs
        M2 = S.block(H, [-d[0], -d[1], rt[2]], [0, 0, rs[2]]) / S.MU0
        check(np.abs(P @ M @ P - M2.T).max() < 1e-12, "fixture pair h = %g: mirror and reciprocity" % H)
    check(len(mirror) >= 1, "fixtures hold a mirror pair")

    pos = np.array([[0.0, 0.0, 0.6], [1.1, 0.4, 1.3]])
    got = S.fibflow_matrix({"channel": {"walls": 1}, "flow": {"type": "shear"},
                            "model": {"rung": "rpy-wall1"}}, pos)
    if got is None:
        print("test_slit_reference: no fibflow program, the rpy-wall1 comparison is skipped")
    else:
        e = S._compare_blocks(got[0], got[1], 1e300, ["bottom"])
        check(e < 1e-9, "bottom reflection = fibflow rpy-wall1: %.1e mu0" % e)
    return check.summary()


if __name__ == "__main__":
    sys.exit(main())
