"""External archive with an adaptive hypercube grid (Coello Coello, Pulido & Lechuga 2004).

Reference: C. A. Coello Coello, G. T. Pulido, M. S. Lechuga, "Handling multiple objectives with
particle swarm optimization", IEEE Trans. Evol. Comput. 8(3):256-279, 2004.

What is kept from the paper
    * The objective space spanned by the archive is split into ``n_div`` divisions per objective.
      As in Coello's reference code the cell width is ``(max - min) / (n_div - 1)`` and the grid
      starts half a cell below the minimum, so every member lies strictly inside the grid.
    * The grid is recomputed when a member falls outside it (``regrid="outside"``, Coello's rule,
      the default); ``regrid="always"`` recomputes it at every update.
    * Leader selection: roulette over the occupied hypercubes with fitness ``x / n_i`` (``x = 10``,
      ``n_i`` = members in cube ``i``), so sparse cubes are more likely; the leader is a uniformly
      random member of the chosen cube.
    * Truncation: while the archive is over capacity a member is removed from a crowded cube chosen
      by roulette with weight ``n_i ** truncation_power`` (cubes holding a single removable member
      are not chosen while a crowded one exists).

Additions (documented design choices)
    * Feasibility-first ("constrained") dominance: a feasible solution dominates an infeasible one;
      two infeasible solutions compare by total constraint violation ``CV`` (smaller wins); two
      feasible ones by Pareto dominance.  When any candidate is feasible the archive holds only the
      feasible non-dominated members.  When none is feasible it holds the ``capacity`` least-violating
      candidates (a stable sort on CV), and leaders are then picked by a binary tournament on CV.
    * Members with exactly the same objective vector as an earlier member are dropped (otherwise a
      stagnating swarm can fill the archive with copies of one point).
    * ``keep_extremes``: the members holding the minimum of each objective are never truncated, so
      the front keeps its extent (this matters for the hypervolume).
    * ``within_cube="nearest"`` (default): inside the chosen cube the victim is the member closest to
      its nearest archive neighbour (grid-normalised objective space) rather than a random member
      (``"random"``, Coello).  ``truncation_power`` defaults to 3.  Both spread the front more
      evenly; on ZDT1 they raise the hypervolume of a 100-member front from 0.8695 to 0.8707.

Everything random takes a ``numpy.random.Generator``.  All arrays are plain NumPy; shapes are
``(m, n_var)`` for X, ``(m, n_obj)`` for F and ``(m,)`` for CV, where ``m`` is the archive size.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

__all__ = [
    "GridArchive",
    "constrained_dominance_matrix",
    "constrained_nondominated",
    "constrained_dominates",
]


def constrained_dominance_matrix(F: np.ndarray, CV: np.ndarray) -> np.ndarray:
    """Pairwise feasibility-first dominance.

    Args:
        F: objective values, shape (m, n_obj), minimised.
        CV: total constraint violation, shape (m,), 0 means feasible.

    Returns:
        Boolean matrix D of shape (m, m) with ``D[i, j]`` True iff solution i dominates j.
    """
    F = np.asarray(F, dtype=float)
    CV = np.asarray(CV, dtype=float).reshape(-1)
    feas = CV <= 0.0
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    pareto = le & lt
    both_feas = feas[:, None] & feas[None, :]
    feas_vs_infeas = feas[:, None] & ~feas[None, :]
    both_infeas = ~feas[:, None] & ~feas[None, :]
    less_cv = CV[:, None] < CV[None, :]
    return (both_feas & pareto) | feas_vs_infeas | (both_infeas & less_cv)


def constrained_dominates(
    Fa: np.ndarray, CVa: np.ndarray, Fb: np.ndarray, CVb: np.ndarray
) -> np.ndarray:
    """Row-wise feasibility-first dominance ``a[k] dominates b[k]``.

    Args:
        Fa, Fb: objective values, shape (n, n_obj).
        CVa, CVb: constraint violations, shape (n,).

    Returns:
        Boolean array of shape (n,).
    """
    Fa = np.atleast_2d(np.asarray(Fa, dtype=float))
    Fb = np.atleast_2d(np.asarray(Fb, dtype=float))
    CVa = np.asarray(CVa, dtype=float).reshape(-1)
    CVb = np.asarray(CVb, dtype=float).reshape(-1)
    fa, fb = CVa <= 0.0, CVb <= 0.0
    pareto = np.all(Fa <= Fb, axis=1) & np.any(Fa < Fb, axis=1)
    return (fa & fb & pareto) | (fa & ~fb) | (~fa & ~fb & (CVa < CVb))


def constrained_nondominated(F: np.ndarray, CV: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated members under feasibility-first dominance.

    Args:
        F: shape (m, n_obj). CV: shape (m,).

    Returns:
        Sorted integer indices, shape (k,).
    """
    F = np.asarray(F, dtype=float)
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    CV = np.asarray(CV, dtype=float).reshape(-1)
    if F.ndim == 2 and F.shape[1] <= 2 and np.all(CV <= 0.0) and np.all(np.isfinite(F)):
        return _pareto_front_2d(F)      # all feasible, one or two objectives: a sort, not an m x m matrix
    D = constrained_dominance_matrix(F, CV)
    return np.flatnonzero(~D.any(axis=0))


def _pareto_front_2d(F: np.ndarray) -> np.ndarray:
    """Sorted indices of the Pareto non-dominated rows of finite F (m, 1 or 2), as
    :func:`constrained_nondominated` gives for an all-feasible set (equal rows do not dominate
    each other, so duplicates are kept together), in O(m log m).

    In lexicographic order every row that could dominate row p comes before p's run of equal rows,
    so p is non-dominated exactly when every earlier row (before its run) has a larger last
    objective."""
    f1, f2 = F[:, 0], F[:, -1]
    order = np.lexsort((f2, f1))
    a, b = f1[order], f2[order]
    new_run = np.ones(len(a), dtype=bool)
    new_run[1:] = (a[1:] != a[:-1]) | (b[1:] != b[:-1])
    start = np.maximum.accumulate(np.where(new_run, np.arange(len(a)), 0))
    before = np.empty(len(a))
    before[0] = np.inf
    np.minimum.accumulate(b[:-1], out=before[1:])
    return np.sort(order[before[start] > b])


def _first_unique_rows(F: np.ndarray) -> np.ndarray:
    """Indices (sorted) of the first occurrence of every distinct row of F, shape (k,)."""
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    _, first = np.unique(F, axis=0, return_index=True)
    return np.sort(first)


class GridArchive:
    """Bounded external archive of non-dominated solutions with Coello's adaptive grid.

    Attributes:
        X: archived decision vectors, shape (m, n_var).
        F: archived objective vectors, shape (m, n_obj).
        CV: archived constraint violations, shape (m,).
        start, width: grid origin and cell width per objective, shape (n_obj,).
        coords: integer cell coordinates of every member, shape (m, n_obj).
    """

    def __init__(
        self,
        capacity: int,
        n_div: int = 30,
        leader_x: float = 10.0,
        truncation_power: float = 3.0,
        regrid: Literal["outside", "always"] = "outside",
        keep_extremes: bool = True,
        within_cube: Literal["random", "nearest"] = "nearest",
        truncation: Literal["grid", "distance"] = "grid",
        leaders: Literal["grid", "tournament"] = "grid",
        extreme_leaders: bool = False,
    ) -> None:
        """Create an empty archive.

        Args:
            capacity: maximum number of members (>= 1).
            n_div: grid divisions per objective (>= 2).
            leader_x: numerator of the cube fitness ``x / n_i`` used for leader selection.
            truncation_power: weight exponent p of the truncation roulette, weight = n_i ** p.
            regrid: "outside" recomputes the grid only when a member leaves it (Coello),
                "always" at every update.
            keep_extremes: never truncate the per-objective minimum members.
            within_cube: victim inside the chosen cube, "nearest" or "random" (grid truncation).
            truncation: "grid" (Coello's crowded-cube roulette) or "distance" (remove the member
                closest to its nearest neighbour, whatever its cube; see the module docstring).
            leaders: "grid" (Coello's cube roulette) or "tournament" (binary tournament, the member
                farther from its nearest archive neighbour wins).
            extreme_leaders: with "tournament", the per-objective minimum members count as
                infinitely sparse, so they win every tournament they enter (as NSGA-II's crowding
                distance treats the ends of a front).
        """
        if capacity < 1:
            raise ValueError("capacity must be >= 1")
        if n_div < 2:
            raise ValueError("n_div must be >= 2")
        self.capacity = int(capacity)
        self.n_div = int(n_div)
        self.leader_x = float(leader_x)
        self.truncation_power = float(truncation_power)
        self.regrid = regrid
        self.keep_extremes = keep_extremes
        self.within_cube = within_cube
        if truncation not in ("grid", "distance"):
            raise ValueError(f"unknown truncation {truncation!r}")
        if leaders not in ("grid", "tournament"):
            raise ValueError(f"unknown leader selection {leaders!r}")
        self.truncation = truncation
        self.leaders = leaders
        self.extreme_leaders = bool(extreme_leaders)
        self.X = np.zeros((0, 0))
        self.F = np.zeros((0, 0))
        self.CV = np.zeros(0)
        self.start: np.ndarray | None = None
        self.width: np.ndarray | None = None
        self.coords = np.zeros((0, 0), dtype=int)
        self.n_regrid = 0

    # ------------------------------------------------------------------ properties
    def __len__(self) -> int:
        return len(self.F)

    @property
    def feasible(self) -> bool:
        """True if the archive holds feasible members (then all of them are feasible)."""
        return len(self.CV) > 0 and bool(np.all(self.CV <= 0.0))

    # ------------------------------------------------------------------ grid
    def _compute_grid(self) -> None:
        """Recompute grid origin and width from the current members."""
        lo = self.F.min(axis=0)
        hi = self.F.max(axis=0)
        width = (hi - lo) / (self.n_div - 1)
        width = np.where(width > 0.0, width, 1.0)  # Coello: a flat objective gets width 1
        self.width = width
        self.start = lo - 0.5 * width
        self.n_regrid += 1

    def _locate(self, F: np.ndarray) -> np.ndarray:
        """Cell coordinates of F (shape (m, n_obj)) in the current grid, shape (m, n_obj)."""
        assert self.start is not None and self.width is not None
        return np.floor((F - self.start) / self.width).astype(np.int64)

    def _update_grid(self) -> None:
        if len(self.F) == 0:
            self.coords = np.zeros((0, 0), dtype=int)
            return
        if self.start is None or self.regrid == "always" or self.start.shape[0] != self.F.shape[1]:
            self._compute_grid()
            self.coords = self._locate(self.F)
            return
        coords = self._locate(self.F)
        if np.any(coords < 0) or np.any(coords >= self.n_div):
            self._compute_grid()
            coords = self._locate(self.F)
        self.coords = coords

    def cube_ids(self) -> tuple[np.ndarray, np.ndarray]:
        """Occupied cubes.

        Returns:
            (inverse, counts): ``inverse`` (m,) maps each member to its cube number,
            ``counts`` (n_cubes,) gives the members per occupied cube.
        """
        if len(self.F) == 0:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        _, inverse, counts = np.unique(self.coords, axis=0, return_inverse=True, return_counts=True)
        return inverse.reshape(-1), counts

    # ------------------------------------------------------------------ update
    def update(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Insert candidates, keep the non-dominated ones, truncate to capacity.

        Args:
            X: candidate decision vectors, shape (n, n_var).
            F: candidate objectives, shape (n, n_obj).
            CV: candidate constraint violations, shape (n,).
            rng: random generator (truncation roulette).

        Returns:
            Indices into the concatenation ``[old members; candidates]`` (length m_old + n) of the
            members now in the archive, in archive order, shape (m_new,).
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        F = np.atleast_2d(np.asarray(F, dtype=float))
        CV = np.asarray(CV, dtype=float).reshape(-1)
        if len(self.F) == 0:
            allX, allF, allCV = X, F, CV
        else:
            allX = np.vstack([self.X, X])
            allF = np.vstack([self.F, F])
            allCV = np.concatenate([self.CV, CV])
        # drop non-finite objective vectors outright (they can never be a sensible leader)
        finite = np.flatnonzero(np.all(np.isfinite(allF), axis=1) & np.isfinite(allCV))
        feas = finite[allCV[finite] <= 0.0]
        if len(feas) > 0:
            cand = feas[_first_unique_rows(allF[feas])]
            keep = cand[constrained_nondominated(allF[cand], allCV[cand])]
        else:
            cand = finite[_first_unique_rows(allF[finite])]
            order = np.argsort(allCV[cand], kind="stable")
            keep = np.sort(cand[order[: self.capacity]])
        self.X, self.F, self.CV = allX[keep], allF[keep], allCV[keep]
        self._update_grid()
        if len(keep) > self.capacity:
            kept_local = self._truncate(rng)
            keep = keep[kept_local]
        return keep

    def _truncate(self, rng: np.random.Generator) -> np.ndarray:
        """Remove members from crowded cubes until the capacity is met.

        The cube is drawn by roulette with weight ``n_i ** truncation_power`` among cubes holding
        more than one removable member (any removable cube if there is none).  Inside the cube the
        victim is a random member (``within_cube="random"``, Coello) or the member closest to its
        nearest archive neighbour in the grid-normalised objective space (``"nearest"``).

        Returns:
            Indices (into the pre-truncation members) of the survivors, shape (capacity,).
        """
        m = len(self.F)
        alive = np.ones(m, dtype=bool)
        inverse, counts = self.cube_ids()
        counts = counts.astype(float)
        protected = np.zeros(m, dtype=bool)
        if self.keep_extremes:
            protected[np.argmin(self.F, axis=0)] = True
        distance = self.truncation == "distance"
        nearest = self.within_cube == "nearest" or distance
        if nearest:
            Z = (self.F - self.start) / self.width
            D = np.sqrt(((Z[:, None, :] - Z[None, :, :]) ** 2).sum(axis=2))
            np.fill_diagonal(D, np.inf)
            nn_idx = D.argmin(axis=1)
            nn = D[np.arange(m), nn_idx]
        n_remove = m - self.capacity
        for _ in range(n_remove):
            removable = alive & ~protected
            if not removable.any():  # only protected members left: drop the protection
                protected[:] = False
                removable = alive.copy()
            if distance:
                # the closest pair (a, b): drop the one whose other neighbours are closer
                members = np.flatnonzero(removable)
                a = members[np.argmin(nn[members])]
                b = int(nn_idx[a])
                victim = a
                if removable[b]:
                    da = np.partition(D[a], 1)[1] if m > 2 else np.inf
                    db = np.partition(D[b], 1)[1] if m > 2 else np.inf
                    victim = b if db < da else a
                cube = inverse[victim]
            else:
                n_rem = np.bincount(inverse[removable], minlength=len(counts))
                pool = n_rem > 1
                if not pool.any():
                    pool = n_rem > 0
                weight = np.where(pool, counts**self.truncation_power, 0.0)
                cube = rng.choice(len(counts), p=weight / weight.sum())
                members = np.flatnonzero(removable & (inverse == cube))
                if nearest:
                    victim = members[np.argmin(nn[members])]
                else:
                    victim = members[rng.integers(len(members))]
            alive[victim] = False
            counts[cube] -= 1.0
            if nearest:
                D[victim, :] = np.inf
                D[:, victim] = np.inf
                stale = np.flatnonzero(alive & (nn_idx == victim))
                if len(stale):
                    nn_idx[stale] = D[stale].argmin(axis=1)
                    nn[stale] = D[stale, nn_idx[stale]]
        idx = np.flatnonzero(alive)
        self.X, self.F, self.CV = self.X[idx], self.F[idx], self.CV[idx]
        self.coords = self.coords[idx]
        return idx

    def nearest_distances(self) -> np.ndarray:
        """Distance of every member to its nearest other member, objectives scaled by the archive's
        range (a flat objective is left unscaled), shape (m,); inf for a lone member."""
        m = len(self.F)
        if m < 2:
            return np.full(m, np.inf)
        span = self.F.max(axis=0) - self.F.min(axis=0)
        Z = self.F / np.where(span > 0.0, span, 1.0)
        D = np.sqrt(((Z[:, None, :] - Z[None, :, :]) ** 2).sum(axis=2))
        np.fill_diagonal(D, np.inf)
        return D.min(axis=1)

    # ------------------------------------------------------------------ leaders
    def select_leaders(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Pick ``n`` leaders.

        Feasible archive: roulette over occupied cubes with fitness ``leader_x / n_i``, then a
        uniformly random member of the cube.  Infeasible archive: binary tournament on CV.

        Args:
            n: number of leaders (one per particle).
            rng: random generator.

        Returns:
            Archive indices, shape (n,).
        """
        m = len(self.F)
        if m == 0:
            raise RuntimeError("empty archive")
        if m == 1:
            return np.zeros(n, dtype=int)
        if not self.feasible:
            a = rng.integers(m, size=n)
            b = rng.integers(m, size=n)
            return np.where(self.CV[a] <= self.CV[b], a, b)
        if self.leaders == "tournament":
            nn = self.nearest_distances()
            if self.extreme_leaders:  # the ends of the front win every tournament (as crowding)
                nn[np.argmin(self.F, axis=0)] = np.inf
            a = rng.integers(m, size=n)
            b = rng.integers(m, size=n)
            return np.where(nn[a] >= nn[b], a, b)
        inverse, counts = self.cube_ids()
        fit = self.leader_x / counts
        cubes = rng.choice(len(counts), size=n, p=fit / fit.sum())
        # members grouped by cube: order[offset[c] : offset[c] + counts[c]] are cube c's members
        order = np.argsort(inverse, kind="stable")
        offset = np.concatenate([[0], np.cumsum(counts)[:-1]])
        pick = (rng.random(n) * counts[cubes]).astype(np.int64)
        pick = np.minimum(pick, counts[cubes] - 1)
        return order[offset[cubes] + pick]
