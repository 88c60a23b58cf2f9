"""dual_arm_guard: the mutual collision guard for two robot arms, from Python.

* :class:`Guard` — the guard (the PUMA 560 pair, or a cell file's arms): ``step``, ``reset``,
  ``closest_pairs`` (the k closest pairs with their distance Jacobians, for QP controllers),
  ``distance_batch`` (many configurations, multithreaded in Rust), ``check_trajectory``.
* :func:`simulate` — one closed-loop run of the co-simulation harness (the code
  ``cargo paper --rust`` runs) with overrides, as arrays; :class:`Simulator` reuses one world
  and guard run after run.
* ``dual-arm-guard-verify`` and ``dual-arm-guard-sweep`` (:mod:`dual_arm_guard.verify`,
  :mod:`dual_arm_guard.sweep`) — the same on a Dask cluster.

Every call that loops releases the GIL. Bad input (shapes, dtypes, NaN, a broken cell file)
raises ``ValueError`` with the Rust API's message.
"""

import numpy as np

from . import _native
from ._native import Simulator, shipped_runs

__all__ = ["Guard", "Simulator", "simulate", "shipped_runs", "__version__"]
__version__ = _native.__version__


def _real(x, name):
    a = np.asarray(x)
    if a.dtype.kind not in "iuf":
        raise ValueError(f"{name} must hold real numbers, got dtype {a.dtype}")
    return a


def _vector(x, name):
    a = _real(x, name)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array, got shape {a.shape}")
    return a.astype(np.float64, copy=False).tolist()


def _count(x, name):
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < 0:
        raise ValueError(f"{name} must be a whole number >= 0, got {x!r}")
    return int(x)


def _matrix(x, name):
    a = _real(x, name)
    if a.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (rows, joints), got shape {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


class Guard(_native.Guard):
    """``Guard(cell=None, **config)``: the PUMA cell, or the cell file at ``cell``.

    ``config`` takes the guard's parameters by name — ``k1``, ``k2``, ``k3``, ``d0``,
    ``force_cap``, ``ddf_time_constant``, ``mass_ratio_limit``, ``distance_mode``
    (``"hierarchical"`` or ``"all_pairs"``) — and, for the PUMA cell, ``base1``/``base2`` as
    ``(x, y, z[, yaw])``. A cell's ``[guard]`` table gives the defaults the keywords override.
    """

    def __new__(cls, cell=None, **config):
        return super().__new__(cls, None if cell is None else str(cell), **config)

    def step(self, q1, dq1, q2, dq2, dt, pairs=0):
        """One control sample ``dt`` s after the previous one; returns a dict: ``dtau1``,
        ``dtau2`` (arrays, N·m), ``distance``, ``distance_rate``, ``p1``, ``p2``, ``normal``,
        ``link1``/``link2`` (and their ``_name``), ``body1``/``body2``, ``owner1``/``owner2``,
        ``force``, ``collision``, ``penetration_depth``, ``limit_warning``, ``gjk_calls``,
        ``blended_pairs``; with ``pairs=k`` also ``pairs``, the step's ``k`` closest pairs
        (see :meth:`closest_pairs`)."""
        return super().step(
            _vector(q1, "q1"), _vector(dq1, "dq1"), _vector(q2, "q2"), _vector(dq2, "dq2"),
            float(dt), _count(pairs, "pairs"),
        )

    def closest_pairs(self, k=4, reach=None):
        """The ``k`` closest body pairs of the last step, within ``reach`` (m, default ``d0``)
        of the minimum distance, closest first (in contact deepest first): a list of dicts
        with the CLI's keys — ``d``, ``signed_distance`` (``-depth`` in contact), ``depth``,
        ``collision``, ``normal`` (side 1 to side 2), ``p1``, ``p2``, ``link1_name``,
        ``link2_name``, ``link1``, ``link2``, ``pair``, ``body1``, ``body2``, ``owner1``,
        ``owner2`` — and ``jd``, the distance Jacobian row (n1 + n2,), so that the rate of
        ``signed_distance`` is ``jd @ np.concatenate([dq1, dq2])``: the constraint row of a
        velocity damper ``jd @ dq >= -xi (d - d_s) / (d_i - d_s)``."""
        return super().closest_pairs(
            _count(k, "k"), None if reach is None else float(reach)
        )

    def distance_batch(self, Q1, Q2, mode="hierarchical", threads=None, pairs=0):
        """Minimum distance of every row of ``Q1`` (N, n1) against the same row of ``Q2``
        (N, n2). Returns arrays: ``distance`` (N,), ``p1``, ``p2``, ``normal`` (N, 3),
        ``link1``, ``link2``, ``body1``, ``body2``, ``owner1``, ``owner2`` (0 arm 1, 1 arm 2,
        2 obstacle), ``pair``, ``collision``, ``gjk_calls``, and ``body_names[owner][body]``.
        With ``pairs=k`` also ``pairs``, each row's ``k`` closest pairs (as
        :meth:`closest_pairs` ranks them) as arrays: ``count`` (N,), ``distance``,
        ``signed_distance`` (N, k), ``normal``, ``p1``, ``p2`` (N, k, 3), ``jd``
        (N, k, n1 + n2), ``pair``, ``link1``, ``link2``, ``body1``, ``body2``, ``owner1``,
        ``owner2`` (N, k); an empty slot has ``pair`` -1, distances of
        ``np.finfo(float).max`` and zeros, as the FMU's slots (``k`` beyond the model's pair
        count is that count). Runs on ``threads`` threads (default: every core); the answer
        does not depend on it."""
        return super().distance_batch(
            _matrix(Q1, "Q1"), _matrix(Q2, "Q2"), mode, threads, _count(pairs, "pairs")
        )

    def check_trajectory(self, Q1, Q2, margin, t=None, mode="hierarchical", threads=None):
        """Along a trajectory (rows of ``Q1``, ``Q2``; times ``t``, default the row index):
        ``min_distance``, ``min_index``, ``min_time``, the closest bodies (``link1``,
        ``link2``, their ``_name``, ``owner1``, ``owner2``, ``p1``, ``p2``), the first sample
        closer than ``margin`` (``first_violation_index``/``_time``, None when there is
        none), ``collision`` (any sample in contact) and ``samples``."""
        if t is not None:
            t = _real(t, "t").astype(np.float64).reshape(-1, 1)
        return super().check_trajectory(
            _matrix(Q1, "Q1"), _matrix(Q2, "Q2"), float(margin), t, mode, threads
        )

    def __reduce__(self):
        raise TypeError(
            "a Guard holds native state and is not pickled: send the cell path and the "
            "configuration and build the Guard where it runs"
        )


def simulate(scenario, run=None, **overrides):
    """One closed-loop run of the harness with the guard in-process (what
    ``cargo paper --rust`` runs): ``scenario`` is a scenario file (``run`` names one of its
    runs when it has several) or a shipped run's name (``A_impedance``, ``ur5_guarded``, …).

    ``overrides``: ``k1``, ``k2``, ``k3``, ``d0``, ``force_cap``, ``ddf_time_constant``,
    ``mass_ratio_limit``, ``comm_step``, ``apply``, ``duration``, ``dt``,
    ``arm1_offset_deg``/``arm2_offset_deg`` (added to the start pose, per joint, degrees),
    ``base2_offset`` ``(dx, dy, dz[, dyaw])`` (the PUMA cell's arm 2 moved).

    Returns the time series as arrays — ``t``; ``q1``, ``dq1``, ``qd1``, ``tau_cmd1``,
    ``dtau1`` (N, n1) and the same for arm 2; the guard's ``d``, ``link1``, ``link2``,
    ``force``, ``collision``; ``sampled``; the monitor's ``d_true``, ``contact``,
    ``monitor_link1``/``2`` (and ``d_obstacle`` for a cell with obstacles) — and ``summary``
    (``min_distance``, ``min_time``, ``collision``, ``first_contact``, ``link_names``, …)."""
    return _native.simulate(str(scenario), run, **overrides)
