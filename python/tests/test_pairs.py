"""The closest pairs from Python: against the CLI's `distance --pairs` JSON bit for bit, across
thread counts, from a step, and their Jacobian as the rate of the reported distance (a central
difference of the batch's own distances)."""

import numpy as np
import pytest

import dual_arm_guard as dag
from conftest import ROOT
from test_api import cli_rows, random_rows

UR5 = str(ROOT / "cells" / "ur5_pair.toml")
OWNERS = ["arm1", "arm2", "obstacle"]
EMPTY = np.finfo(np.float64).max


@pytest.mark.parametrize("cell", [None, UR5])
def test_batch_pairs_equal_the_cli_bit_for_bit(cli, cell):
    g = dag.Guard(cell)
    q1, q2 = random_rows(250, g.dof, seed=11)
    k = 5
    want = cli_rows(cli, q1, q2, ["--pairs", str(k)] + ([] if cell is None else ["--cell", cell]))
    got = g.distance_batch(q1, q2, pairs=k)
    p, names = got["pairs"], got["body_names"]
    n = sum(g.dof)
    assert p["distance"].shape == (250, k) and p["jd"].shape == (250, k, n)
    assert p["normal"].shape == (250, k, 3) and p["count"].shape == (250,)
    for i, w in enumerate(want):
        wp = w["pairs"]
        assert p["count"][i] == len(wp), i
        # The first pair is the minimum distance the row reports.
        assert p["distance"][i, 0] == got["distance"][i]
        for s in range(k):
            if s >= len(wp):
                assert p["pair"][i, s] == -1 and p["distance"][i, s] == EMPTY
                assert not p["jd"][i, s].any() and not p["normal"][i, s].any()
                continue
            x = wp[s]
            assert p["distance"][i, s] == x["d"], (i, s)
            assert p["signed_distance"][i, s] == x["signed_distance"]
            for key in ("normal", "p1", "p2", "jd"):
                assert p[key][i, s].tolist() == x[key], (i, s, key)
            for key in ("link1", "link2", "pair", "body1", "body2"):
                assert p[key][i, s] == x[key], (i, s, key)
            assert [OWNERS[p["owner1"][i, s]], OWNERS[p["owner2"][i, s]]] == \
                [x["owner1"], x["owner2"]]
            assert names[p["owner1"][i, s]][p["body1"][i, s]] == x["link1_name"]
            assert names[p["owner2"][i, s]][p["body2"][i, s]] == x["link2_name"]
    # Random configurations hold contacts (signed distance < 0) and rows with empty slots.
    assert (p["signed_distance"] < 0).any()
    assert (p["count"] < k).any() or cell is not None


def test_batch_pairs_do_not_depend_on_the_thread_count():
    g = dag.Guard()
    q1, q2 = random_rows(601, g.dof, seed=12)
    ref = g.distance_batch(q1, q2, threads=1, pairs=3)["pairs"]
    for threads in (2, 5):
        got = g.distance_batch(q1, q2, threads=threads, pairs=3)["pairs"]
        for key in ref:
            assert np.array_equal(got[key], ref[key]), (threads, key)
    # No pairs asked for, no entry; more than the model has are that many.
    assert "pairs" not in g.distance_batch(q1[:3], q2[:3])
    many = g.distance_batch(q1[:3], q2[:3], pairs=10**6)["pairs"]
    assert many["distance"].shape[1] == 16  # the PUMA pair checks 4 x 4 link bodies


def test_a_steps_pairs_are_its_closest_pairs_and_jd_is_the_distance_rate():
    """`jd @ dq` equals the central difference of the closest pair's distance along `dq` (both
    from the package), away from switches of the closest pair."""
    g = dag.Guard()
    rng = np.random.default_rng(13)
    checked = 0
    h = 1e-6
    with pytest.raises(ValueError, match="run one first"):
        g.closest_pairs()
    for _ in range(400):
        q1, q2 = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-np.pi, np.pi, 6)
        dq1, dq2 = rng.normal(size=6), rng.normal(size=6)
        g.reset()
        out = g.step(q1, dq1, q2, dq2, 1e-3, pairs=4)
        pairs = out["pairs"]
        again = g.closest_pairs(4)
        for a, b in zip(pairs, again):
            assert {k: v for k, v in a.items() if k != "jd"} == \
                {k: v for k, v in b.items() if k != "jd"}
            assert np.array_equal(a["jd"], b["jd"])
        assert pairs[0]["d"] == out["distance"]
        if out["collision"] or (len(pairs) > 1 and pairs[1]["d"] - pairs[0]["d"] < 1e-4):
            continue
        dq = np.concatenate([dq1, dq2])
        step = np.stack([np.concatenate([q1, q2]) + s * h * dq for s in (1, -1)])
        d = g.distance_batch(step[:, :6], step[:, 6:])["distance"]
        fd = (d[0] - d[1]) / (2 * h)
        rate = pairs[0]["jd"] @ dq
        # Truncation (h² d''' ~ 1e-12 m/s) and rounding (~1e-16 m / h = 1e-10 m/s) of the
        # difference, and GJK's tolerance on the witness points.
        assert abs(rate - fd) <= 1e-5 * (1 + abs(rate)), (rate, fd)
        checked += 1
    assert checked > 200


def test_bad_pair_counts_are_value_errors():
    g = dag.Guard()
    q = np.zeros((1, 6))
    for bad in (-1, 1.5, True, "4"):
        with pytest.raises(ValueError, match="whole number"):
            g.distance_batch(q, q, pairs=bad)
    g.step(np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), 1e-3)
    with pytest.raises(ValueError, match="reach"):
        g.closest_pairs(4, reach=-1.0)
