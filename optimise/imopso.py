"""IMOPSO: MOPSO (Coello Coello et al. 2004) with the three improvements of the paper's section 4.2.

The class follows pymoo 0.6.2's ``Algorithm`` API, so
``pymoo.optimize.minimize(problem, IMOPSO(pop_size=100), ("n_gen", 300), seed=1)`` works on any
box-bounded pymoo ``Problem`` (any ``n_obj >= 1``, inequality constraints ``G <= 0`` optional).
``res.X``, ``res.F``, ``res.G`` are the external archive (the approximated Pareto front).

Two configurations (issue 11):
    * ``IMOPSO.paper()`` (``PAPER_CONFIG``) is the faithful one: the paper's three mechanisms on
      Coello's grid-archive MOPSO, exactly as described below.  The paper's Table 2 reproduction
      uses it (``optimise.algorithms.make_algorithm(name, pop, paper=True)``); ``MOPSO`` is it with
      the three improvements off.
    * ``IMOPSO()`` (the default) keeps the three mechanisms (eqs. 22-25), each switchable as before,
      and changes what the paper does not specify or what measurably fails on standard problems
      (``python -m optimise.bench_suite``: 25,000 evaluations, pop 100, HV normalised by the true
      front, reference 1.1; "k seeds" = median over seeds 0..k-1).  It is a swarm/GA hybrid: late in
      the run most particles are placed by recombining archive leaders instead of flying.

      1. Archive and leaders in objective space by distance, not by the grid
         (``archive_truncation="distance"``, ``leader_selection="tournament"``).  With 30
         divisions per objective the 3-objective grid has 27,000 cells for 100 members: on DTLZ2
         every member sits alone in its cell from generation 50 on, so the cell roulettes of
         Coello's leader selection and truncation become uniform random choices.  Truncation now
         removes, one at a time, the member closest to its nearest neighbour (of the closest pair,
         the one whose second neighbour is nearer; the per-objective extremes are kept) and a
         leader is the sparser of two random members (larger nearest-neighbour distance); the
         per-objective minimum members count as infinitely sparse (``extreme_leaders``, as
         NSGA-II's crowding distance treats the ends of a front).  DTLZ2: HV 0.549 -> 0.673.
         ``"grid"`` restores Coello's rules; ``"auto"`` uses the grid up to two objectives.
      2. Leader moves (``leader_mutation=0.9``, ``leader_move="sbx"``): at generation t a share
         q = 0.9 min(1, t / T) of the particles not mutated by eq. 25, T = max(t_max / 4,
         min(10, t_max)) (``leader_ramp_end``, ``leader_ramp_min``), is not flown but placed at a
         child of its leader and a second leader (same tournament; ``leader_partner="archive"``):
         SBX (index ``sbx_eta`` = 30, each variable with probability 1/2), then polynomial mutation
         (index 20, each variable with probability 1/n and possibly none, as NSGA-II's PM;
         ``leader_pm_force=False``); its velocity is reset to 0 (``leader_velocity="zero"``).
         Why, measured: with the paper's coefficients the swarm does not contract (c1 + c2 =
         4.2-4.8 is outside PSO's stable region for every w; on WFG4 the median velocity, the norm
         over the 24 variables in box widths, stays at 0.9-1.4 for the whole run) and after the first fifth of the run flying
         particles no longer enter the archive (WFG4, seed 0, old default: 1 of 2,760 flights in
         the second fifth, 0 of 1,881 and 0 of 1,073 later; the leader perturbations supplied all
         446-538 archive entries per fifth).  The archive then sits far from the front (WFG4:
         median distance 0.017 against NSGA-II's 0.006, normalised, evenly along the front).
         Each part, measured in this order (3-6 seeds; ZDT4 / WFG4 / WFG8 unless said):
         the old default (10 seeds) 0.843 / 0.384 / 0.298;  SBX with the particle's pbest as the
         partner 0.746 / 0.379 / 0.303 (pbests of an uncontracted swarm are poor), with a second
         leader 0.860 / 0.389 / 0.307 (WFG3 0.665 -> 0.684, WFG7 0.393 -> 0.411);  the share ramped
         over a quarter of the run instead of the whole run 0.828 / 0.399 / 0.314;  extremes win
         the tournaments 0.838 / 0.399 / 0.316 (6 seeds; ZDT4 seed 2: 0.793 -> 0.866, the front's
         f1 range at the end 0-0.74 -> 0-0.98: without it the archive reaches ZDT4's global basin
         with all members at f1 < 0.3 and spreads along the front too slowly);  PM no longer
         forced on every child 0.868 / 0.405 / 0.318 (the forced variable perturbed every child by
         ~5 % of the box);  SBX index 30 instead of 20 0.870 / 0.407 / 0.316;  velocity reset
         0.872 / 0.410 / 0.315.  The floor of 10 generations on T: a 10-generation run (the
         suspension check, pop 20) reached the full share by generation 3 and its front's HV fell
         from 0.5853 to 0.5823 (20 seeds); with the floor 0.5850.
      3. Clerc's constriction eased in (``constriction="anneal"``, ``anneal_power=0.1``):
         chi_eff = 1 - (t / t_max)^0.1 (1 - chi), 0.63 of the full effect at 1 % of the run, 0.79
         at 10 %.  10 seeds: WFG4 0.408 -> 0.412, WFG8 0.315 -> 0.316 (from losses to NSGA-II to
         ties), DTLZ3 0.71 (0.72 without it, 5 seeds).  The full factor (``constriction=True``)
         reaches DTLZ3's front on only 2 of 6 seeds (median 0.04), and on the paper's swarm it
         destroys the exploration of ZDT4 (0.861 -> 0.000) and DTLZ1 (0.84 -> 0.10).
      Result (one run of the suite, 10 seeds, README): against NSGA-II 14 wins and 5 ties (ZDT4,
      DTLZ1, WFG4, WFG8, WFG9; noise = the larger 95 % seed-bootstrap half-width of the two
      medians), no loss; the previous default lost ZDT4, WFG2-4, WFG7 and WFG8 by 0.011-0.029.
      ZDT4 0.869, DTLZ2 0.737, DTLZ3 0.707 (NSGA-II 0.000), WFG4 0.412, WFG8 0.316 (NSGA-II 0.317).
      Leader moves act only with two or more objectives (with one objective there is a single
      leader, and it would collapse the swarm on it); the constriction acts on every problem.
      Flying still matters: with the default, flights supply 5-10 % of the archive entries on
      ZDT4 and DTLZ3 after the first fifth of the run (under 1 % on WFG4).
      Not adopted, measured: a differential-evolution leader move (``leader_move="de"``, WFG4
      0.371), a constant share of 0.5 instead of the ramp (DTLZ1 0.74), the ramp over the whole run
      (10 seeds: WFG4 0.408, a loss to NSGA-II), PM index 30 (WFG4 0.405); before the leader
      recombination: polynomial mutation of the flying particles with a floor on eq. 25's
      probability (SMPSO style; DTLZ2 0.528-0.689, ZDT4 0.75), a mutation floor on the paper's
      range operator, per-dimension random factors (ZDT1 0.80, DTLZ1 0), a smaller velocity clamp
      (ZDT4 0), the "inverse" inertia rule and the "opposite" coefficient shift (ZDT4 0-0.18),
      an adaptive number of grid divisions (``n_div="auto"``, DTLZ2 0.628).

Notation: ``t`` is pymoo's generation counter ``n_iter`` (t = 1 is the random initial swarm, the
first swarm move produces generation 2), ``t_max`` the number of generations of the run.

Base algorithm (the "classic MOPSO" when all three switches are off), as in Coello 2004 and his
reference code:
    v <- w v + c1 r1 (pbest - x) + c2 r2 (leader - x),   r1, r2 ~ U(0, 1)
    x <- x + v,  with w = 0.4, c1 = c2 = 1.0, velocities initialised to 0,
leaders from the adaptive-grid archive (``optimise.archive.GridArchive``), personal best replaced
when the new position dominates it and with probability 1/2 when neither dominates, positions
clipped to the box with the velocity component reversed, and Coello's mutation: with probability
``p = (1 - t / (t_max * mutation_rate)) ** 1.5`` (0 once t >= t_max * mutation_rate, rate 0.5)
one random dimension j of the particle is redrawn uniformly from
``[x_j - p (xu_j - xl_j) / 2, x_j + p (xu_j - xl_j) / 2]`` clipped to the box.

Scalar fitness (the paper uses a particle's "fitness" but never defines it for two objectives):
    phi_i = mean_j (F_ij - z*_j) / s_j
with z* the ideal point of the archive (best value of each objective found so far) and s_j the
extent of the archive front in objective j (nadir - ideal); where that extent is zero (always for a
single-objective problem) s_j is the spread of the current swarm, max_i F_ij - z*_j (1 if that is
zero too).  So phi ~ 0.5 on a linear front and grows with the distance to the front.  Infeasible
particles get ``phi = max(phi_feasible, 1) + CV_i / max CV`` so they rank behind every feasible one.

Improvement 1, adaptive inertia weight (eq. 22).  The extraction reads
"w = w_max (1 - t_c/t_max), f_diff . delta_w ; w_min + (w_max - w_min) exp(0.1 x t_c/t_max), else"
with signs lost.  Our reading (tau = t / t_max):
    w_low  = max(w_min, w_max (1 - tau))                        (decays to w_min)
    w_high = w_min + (w_max - w_min) exp(-0.1 tau)              (stays near w_max)
and f_diff = min(1, std(phi) / mean(phi)) over the swarm, the coefficient of variation of the
scalar fitness (0 when all particles have the same fitness).  The prose of section 4.2 says: "when
the fitness diversity among the particles is high, the inertia weight is increased to promote global
exploration ... when the fitness diversity is low, the inertia weight is decreased to enhance local
exploitation".  Hence the default ``inertia_rule="paper"``:
    w = w_high if f_diff >= delta_w else w_low.
``inertia_rule="inverse"`` implements the opposite (textbook) reading, low diversity -> larger w:
    w = w_low if f_diff >= delta_w else w_high.
w always lies in [w_min, w_max].

Improvement 2, dynamic flight parameters (eqs. 23-24), per particle:
    c1 = a1 sigmoid(d_p) + b1,   c2 = a2 sigmoid(d_g) + b2,    sigmoid(z) = 1 / (1 + exp(-z))
    d_p = ||x - pbest|| / ||xu - xl||,   d_g = ||x - leader|| / ||xu - xl||   (both in [0, 1])
    delta = gamma_c * clip(phi_i - mean(phi), -1, 1)
    c1 <- c1 + delta,   c2 <- c2 + delta     (``coefficient_shift="paper"``)
The text says that when a particle is worse than average (f_cur > f_avg) "c1 and c2 are
appropriately increased to enhance global exploration" and the extracted eq. 24 shows "+" in both
lines, hence both are shifted by the same signed amount.  ``coefficient_shift="opposite"``
(c2 <- c2 - delta: a worse particle trusts its own memory more and the leader less) is available.
Bounds: c1 in [a1/2 + b1 - gamma_c, a1 sigmoid(1) + b1 + gamma_c] = [1.65, 2.197] and
c2 in [a2/2 + b2 - gamma_c, a2 sigmoid(1) + b2 + gamma_c] = [2.40, 2.831] with Table 3 values.

Improvement 3, adaptive mutation probability (eq. 25):
    p(t) = (1 - (t - 1) / (t_max - 1)) ** (1 / eta),   eta = 0.1
so p(1) = 1, p(t_max) = 0 and with the exponent 10 it decays fast (p = 0.35 at 10 % of the run).
Each particle is mutated with probability p, on one random dimension j, redrawn uniformly in
``[x_j - p (xu_j - xl_j), x_j + p (xu_j - xl_j)]`` clipped to the box (the range shrinks with p;
this is the non-uniform mutation of the MATLAB MOPSO of Yarpiz that eq. 25 is taken from).  The
mutation acts on the new position before it is evaluated, so a generation costs ``pop_size``
evaluations.

Further design choices (not in the paper, kept explicit; chosen with ``optimise/bench_suite.py``, which supersedes the earlier ZDT/DTLZ script):
    * ``random_factors="particle"``: r1 and r2 are drawn once per particle and generation (as in
      jMetal's SMPSO) instead of once per dimension (Coello; ``"dimension"``).  This is the single
      most effective choice: with per-dimension factors the median HV over 10 seeds at 25,000
      evaluations drops from 0.871 / 0.537 / 1.328 to 0.467 / 0.128 / 0.708 on ZDT1 / 2 / 3.
      ``MOPSO`` shares it, so IMOPSO vs MOPSO isolates the three improvements of the paper.
    * velocity clamping to ``max_velocity_rate * (xu - xl)`` per dimension (0.5, as SMPSO);
    * boundary handling: clip the position, multiply the offending velocity component by
      ``boundary_velocity`` (-1 = reverse, as Coello; 0 = stop);
    * archive (``optimise.archive.GridArchive``): truncation roulette weight ``n_i ** 3`` and, inside
      the chosen cube, removal of the member closest to its nearest neighbour instead of a random
      one; the per-objective extreme members are never truncated;
    * constriction (see item 3 above).  The paper's coefficients give c1 + c2 ~ 4.2-4.8, outside the
      stable region of PSO for every w in [0.3, 0.9]: unconstricted (``IMOPSO.paper()``) the swarm
      does not contract, only the velocity clamp bounds it.  ``constriction=True`` scales the
      velocity by Clerc's factor chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)|, phi = c1 + c2 > 4 (as
      SMPSO); ``constriction="anneal"`` blends it in over the run,
      chi_eff = 1 - (t/t_max)^anneal_power (1 - chi).
    * The algorithm state is made of NumPy arrays, pymoo Populations and a NumPy Generator, so the
      whole object pickles; pickling after a generation and continuing reproduces the run exactly.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.core.sampling import Sampling
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from pymoo.termination.max_gen import MaximumGenerationTermination
from pymoo.util.display.multi import MultiObjectiveOutput
from pymoo.util.display.single import SingleObjectiveOutput

from optimise.archive import GridArchive, constrained_dominates
from optimise.leaders import de_move, polynomial_mutation, sbx

__all__ = [
    "IMOPSO",
    "PAPER_CONFIG",
    "MOPSO",
    "adaptive_inertia_weight",
    "flight_coefficients",
    "mutation_probability",
    "coello_mutation_probability",
    "scalar_fitness",
    "fitness_diversity",
]


# ====================================================================================== formulas
def adaptive_inertia_weight(
    f_diff: float,
    t: float,
    t_max: float,
    w_min: float = 0.3,
    w_max: float = 0.9,
    delta_w: float = 0.3,
    rule: Literal["paper", "inverse"] = "paper",
) -> float:
    """Inertia weight of eq. 22 (our reading, see the module docstring).

    Args:
        f_diff: fitness diversity in [0, 1].
        t: current generation (1-based). t_max: generations of the run.
        w_min, w_max: inertia bounds. delta_w: diversity threshold.
        rule: "paper" (high diversity -> large w) or "inverse" (low diversity -> large w).

    Returns:
        w in [w_min, w_max].
    """
    tau = min(max(t / t_max, 0.0), 1.0)
    w_low = max(w_min, w_max * (1.0 - tau))
    w_high = w_min + (w_max - w_min) * math.exp(-0.1 * tau)
    high = f_diff >= delta_w
    if rule == "paper":
        w = w_high if high else w_low
    elif rule == "inverse":
        w = w_low if high else w_high
    else:
        raise ValueError(f"unknown inertia rule {rule!r}")
    return float(min(max(w, w_min), w_max))


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-z))


def flight_coefficients(
    d_p: np.ndarray,
    d_g: np.ndarray,
    phi: np.ndarray,
    a1: float = 1.5,
    a2: float = 1.0,
    b1: float = 1.0,
    b2: float = 2.0,
    gamma_c: float = 0.1,
    shift: Literal["paper", "opposite"] = "paper",
    phi_avg: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-particle c1, c2 of eqs. 23-24.

    Args:
        d_p: normalised distance to the personal best, shape (n,), in [0, 1].
        d_g: normalised distance to the leader, shape (n,), in [0, 1].
        phi: scalar fitness of the particles, shape (n,), lower is better.
        a1, a2, b1, b2: eq. 23 coefficients. gamma_c: eq. 24 adjustment factor.
        shift: "paper" shifts c1 and c2 by +gamma_c (phi - phi_avg); "opposite" shifts c2 by minus.
        phi_avg: swarm mean fitness (defaults to ``phi.mean()``).

    Returns:
        (c1, c2), each shape (n,).
    """
    phi = np.asarray(phi, dtype=float)
    if phi_avg is None:
        phi_avg = float(phi.mean()) if phi.size else 0.0
    c1 = a1 * _sigmoid(np.asarray(d_p, dtype=float)) + b1
    c2 = a2 * _sigmoid(np.asarray(d_g, dtype=float)) + b2
    delta = gamma_c * np.clip(phi - phi_avg, -1.0, 1.0)
    if shift == "paper":
        return c1 + delta, c2 + delta
    if shift == "opposite":
        return c1 + delta, c2 - delta
    raise ValueError(f"unknown coefficient shift {shift!r}")


def mutation_probability(t: float, t_max: float, eta: float = 0.1) -> float:
    """Adaptive mutation probability of eq. 25, p = (1 - (t-1)/(t_max-1))^(1/eta).

    Args:
        t: current generation (1-based). t_max: generations of the run (>= 2). eta: rate coefficient.

    Returns:
        p in [0, 1]; 1 at t = 1, 0 at t >= t_max.
    """
    if t_max <= 1:
        return 0.0
    base = 1.0 - (t - 1.0) / (t_max - 1.0)
    return float(min(max(base, 0.0), 1.0) ** (1.0 / eta))


def coello_mutation_probability(t: float, t_max: float, mutation_rate: float = 0.5) -> float:
    """Coello 2004 mutation probability, (1 - t / (t_max * mutation_rate))^1.5, 0 past the end.

    Args:
        t: current generation. t_max: generations of the run. mutation_rate: fraction of the run
            during which mutation acts.

    Returns:
        p in [0, 1].
    """
    if mutation_rate <= 0.0:
        return 0.0
    base = 1.0 - t / (t_max * mutation_rate)
    return float(max(base, 0.0) ** 1.5)


def scalar_fitness(
    F: np.ndarray, CV: np.ndarray, archive_F: np.ndarray | None = None
) -> np.ndarray:
    """Scalar fitness phi of the particles (lower is better), see the module docstring.

    Args:
        F: particle objectives, shape (n, n_obj).
        CV: particle constraint violations, shape (n,).
        archive_F: objectives of the feasible archive members, shape (m, n_obj), or None.

    Returns:
        phi, shape (n,).
    """
    F = np.atleast_2d(np.asarray(F, dtype=float))
    CV = np.asarray(CV, dtype=float).reshape(-1)
    n = len(F)
    feas = CV <= 0.0
    phi = np.zeros(n)
    if feas.any():
        Ff = F[feas]
        if archive_F is not None and len(archive_F) > 0:
            ideal = np.minimum(archive_F.min(axis=0), Ff.min(axis=0))
            extent = archive_F.max(axis=0) - ideal
        else:
            ideal = Ff.min(axis=0)
            extent = np.zeros(F.shape[1])
        swarm_extent = Ff.max(axis=0) - ideal
        tiny = 1e-12 * (1.0 + np.abs(ideal))
        scale = np.where(extent > tiny, extent, np.where(swarm_extent > tiny, swarm_extent, 1.0))
        phi[feas] = np.mean((Ff - ideal) / scale, axis=1)
    if (~feas).any():
        worst = max(float(phi[feas].max()), 1.0) if feas.any() else 1.0
        cv = CV[~feas]
        finite = np.isfinite(cv)
        cv_max = float(cv[finite].max()) if finite.any() else 1.0
        ratio = np.where(finite, cv / cv_max if cv_max > 0 else 1.0, 1.0)
        phi[~feas] = worst + ratio
    return phi


def fitness_diversity(phi: np.ndarray) -> float:
    """Fitness diversity f_diff = min(1, std(phi) / mean(phi)) (0 if all equal).

    Args:
        phi: scalar fitness, shape (n,), non-negative.

    Returns:
        f_diff in [0, 1].
    """
    phi = np.asarray(phi, dtype=float)
    if phi.size < 2:
        return 0.0
    sd = float(phi.std())
    mu = float(phi.mean())
    if sd <= 1e-15 * (1.0 + abs(mu)):
        return 0.0
    if mu <= 0.0:
        return 1.0
    return min(1.0, sd / mu)


# ====================================================================================== algorithm
# The faithful configuration (the defaults of this module before issue 11): the paper's Table 3
# values and our readings of eqs. 22-25 on Coello's grid-archive MOPSO.  ``IMOPSO.paper()``.
PAPER_CONFIG: dict[str, Any] = dict(
    n_div=30, w_min=0.3, w_max=0.9, delta_w=0.3, a1=1.5, a2=1.0, b1=1.0, b2=2.0, gamma_c=0.1,
    eta=0.1, w=0.4, c1=1.0, c2=1.0, mutation_rate=0.5,
    adaptive_inertia=True, dynamic_coefficients=True, adaptive_mutation=True,
    inertia_rule="paper", coefficient_shift="paper", max_velocity_rate=0.5, boundary_velocity=-1.0,
    constriction=False, anneal_power=1.0, random_factors="particle", leader_x=10.0,
    truncation_power=3.0, regrid="outside", keep_extremes=True, within_cube="nearest",
    archive_truncation="grid", leader_selection="grid", mutation_operator="range",
    mutation_floor=0.0, mutation_eta_m=20.0, leader_mutation=0.0,
    leader_mutation_ramp=False,
)
# Keys added after the stored suite runs, with the value that leaves the algorithm as it was.
_LATE_KEYS: dict[str, Any] = dict(
    leader_move="mutation", leader_partner="pbest", sbx_eta=20.0, leader_ramp_end=1.0, leader_ramp_min=0,
    extreme_leaders=False, leader_velocity="keep", leader_pm_force=True,
)
PAPER_CONFIG.update(_LATE_KEYS)


class IMOPSO(Algorithm):
    """Improved MOPSO (paper section 4.2) on top of Coello's grid-archive MOPSO.

    Args:
        pop_size: swarm size n.
        archive_size: archive capacity (default ``pop_size``).
        n_div: grid divisions per objective.
        w_min, w_max, delta_w: eq. 22 parameters (Table 3 and text).
        a1, a2, b1, b2: eq. 23 (the paper's alpha1, alpha2, beta1, beta2).
        gamma_c: eq. 24 adjustment factor. eta: eq. 25 mutation-rate coefficient.
        t_max: generations used by the schedules; None = take n_max_gen (or n_max_evals / pop_size)
            from the termination, else ``default_t_max``.
        default_t_max: fallback t_max (Table 3: 300).
        w, c1, c2: fixed values used when the corresponding improvement is off (Coello: 0.4, 1, 1).
        mutation_rate: Coello's mutation rate, used when ``adaptive_mutation`` is off.
        adaptive_inertia, dynamic_coefficients, adaptive_mutation: the three switches.
        inertia_rule: "paper" or "inverse", see ``adaptive_inertia_weight``.
        coefficient_shift: "paper" or "opposite", see ``flight_coefficients``.
        max_velocity_rate: velocity clamp as a fraction of the box width.
        boundary_velocity: factor applied to a velocity component whose position hit a bound.
        constriction: False, True (Clerc's factor when c1 + c2 > 4) or "anneal" (blended in over
            the run with exponent ``anneal_power``).
        random_factors: "particle" (r1, r2 per particle) or "dimension" (per dimension, Coello).
        leader_x, truncation_power, regrid, keep_extremes, within_cube: archive settings
            (``GridArchive``).
        archive_truncation: "distance" (default), "grid" (Coello, the paper) or "auto" (grid up to
            two objectives); leader_selection: "tournament" (default), "grid" or "auto".
        mutation_operator: eq. 25's operator, "range" (paper), "polynomial" or "leader";
            mutation_floor: lower bound on eq. 25's probability (0 = paper); mutation_eta_m: index
            of the polynomial mutation.
        leader_mutation: share of particles placed by a leader move instead of flying (0 = paper);
            leader_mutation_ramp: scale that share by t / T, T = max(leader_ramp_end t_max,
            min(leader_ramp_min, t_max)).
        leader_move: "sbx" (SBX of the leader and a partner, then PM) or "mutation" (PM of the
            leader) or "de" (leader + 0.5 (a - b)); leader_partner: "archive" (a second leader) or
            "pbest"; sbx_eta: SBX index; leader_pm_force: PM changes at least one variable;
            leader_velocity: a moved particle's velocity, "zero", "keep" or "move" (the displacement).
        extreme_leaders: the per-objective minimum members win every leader tournament.
        sampling: initial swarm sampling (uniform in the box by default).
    """

    def __init__(
        self,
        pop_size: int = 100,
        archive_size: int | None = None,
        n_div: int | Literal["auto"] = 30,
        w_min: float = 0.3,
        w_max: float = 0.9,
        delta_w: float = 0.3,
        a1: float = 1.5,
        a2: float = 1.0,
        b1: float = 1.0,
        b2: float = 2.0,
        gamma_c: float = 0.1,
        eta: float = 0.1,
        t_max: int | None = None,
        default_t_max: int = 300,
        w: float = 0.4,
        c1: float = 1.0,
        c2: float = 1.0,
        mutation_rate: float = 0.5,
        adaptive_inertia: bool = True,
        dynamic_coefficients: bool = True,
        adaptive_mutation: bool = True,
        inertia_rule: Literal["paper", "inverse"] = "paper",
        coefficient_shift: Literal["paper", "opposite"] = "paper",
        max_velocity_rate: float = 0.5,
        boundary_velocity: float = -1.0,
        constriction: bool | Literal["anneal"] = "anneal",
        anneal_power: float = 0.1,
        random_factors: Literal["dimension", "particle"] = "particle",
        leader_x: float = 10.0,
        truncation_power: float = 3.0,
        regrid: Literal["outside", "always"] = "outside",
        keep_extremes: bool = True,
        within_cube: Literal["random", "nearest"] = "nearest",
        archive_truncation: Literal["auto", "grid", "distance"] = "distance",
        leader_selection: Literal["auto", "grid", "tournament"] = "tournament",
        mutation_operator: Literal["range", "polynomial", "leader"] = "range",
        mutation_floor: float = 0.0,
        mutation_eta_m: float = 20.0,
        leader_mutation: float = 0.9,
        leader_mutation_ramp: bool = True,
        leader_move: Literal["mutation", "sbx", "de"] = "sbx",
        leader_partner: Literal["pbest", "archive"] = "archive",
        sbx_eta: float = 30.0,
        leader_ramp_end: float = 0.25,
        leader_ramp_min: int = 10,
        extreme_leaders: bool = True,
        leader_velocity: Literal["keep", "zero", "move"] = "zero",
        leader_pm_force: bool = False,
        sampling: Sampling | None = None,
        output: Any = None,
        **kwargs: Any,
    ) -> None:
        self._config = {k: v for k, v in locals().items()
                        if k not in ("self", "kwargs", "output", "sampling", "__class__")}
        self._config["sampling"] = type(sampling).__name__ if sampling is not None else "FloatRandomSampling"
        for k, neutral in _LATE_KEYS.items():  # settings added after stored suite runs: signature
            if self._config.get(k) == neutral:  # unchanged while they keep their neutral value
                del self._config[k]
        self._auto_output = output is None
        super().__init__(output=output, **kwargs)
        self.pop_size = int(pop_size)
        self.archive_size = int(archive_size) if archive_size is not None else int(pop_size)
        self.n_div = n_div
        self.w_min, self.w_max, self.delta_w = w_min, w_max, delta_w
        self.a1, self.a2, self.b1, self.b2 = a1, a2, b1, b2
        self.gamma_c, self.eta = gamma_c, eta
        self.t_max_param = t_max
        self.default_t_max = default_t_max
        self.w_fixed, self.c1_fixed, self.c2_fixed = w, c1, c2
        self.mutation_rate = mutation_rate
        self.adaptive_inertia = adaptive_inertia
        self.dynamic_coefficients = dynamic_coefficients
        self.adaptive_mutation = adaptive_mutation
        self.inertia_rule = inertia_rule
        self.coefficient_shift = coefficient_shift
        self.max_velocity_rate = max_velocity_rate
        self.boundary_velocity = boundary_velocity
        self.constriction = constriction
        self.anneal_power = anneal_power
        self.random_factors = random_factors
        self.leader_x = leader_x
        self.truncation_power = truncation_power
        self.regrid = regrid
        self.keep_extremes = keep_extremes
        self.within_cube = within_cube
        self.archive_truncation = archive_truncation
        self.leader_selection = leader_selection
        if mutation_operator not in ("range", "polynomial", "leader"):
            raise ValueError(f"unknown mutation operator {mutation_operator!r}")
        self.mutation_operator = mutation_operator
        self.mutation_floor = float(mutation_floor)
        self.mutation_eta_m = float(mutation_eta_m)
        self.leader_mutation = float(leader_mutation)
        self.leader_mutation_ramp = bool(leader_mutation_ramp)
        if leader_move not in ("mutation", "sbx", "de") or leader_partner not in ("pbest", "archive"):
            raise ValueError(f"unknown leader move {leader_move!r} / partner {leader_partner!r}")
        self.leader_move, self.leader_partner, self.sbx_eta = leader_move, leader_partner, float(sbx_eta)
        self.leader_ramp_end = float(leader_ramp_end)
        self.leader_ramp_min = int(leader_ramp_min)
        self.extreme_leaders = bool(extreme_leaders)
        if leader_velocity not in ("keep", "zero", "move"):
            raise ValueError(f"unknown leader velocity {leader_velocity!r}")
        self.leader_velocity = leader_velocity
        self.leader_pm_force = bool(leader_pm_force)
        self.move_source: np.ndarray | None = None  # last generation: 0 flew, 1 eq. 25, 2 leader move
        self.n_leader_mutated = 0
        self.sampling = sampling if sampling is not None else FloatRandomSampling()

        # state (filled in _setup / _initialize_advance); all NumPy, hence picklable
        self.t_max: int = default_t_max
        self.xl = self.xu = self.v_max = None
        self.X: np.ndarray | None = None  # (n, n_var) current positions
        self.V: np.ndarray | None = None  # (n, n_var) velocities
        self.F: np.ndarray | None = None  # (n, n_obj) current objectives
        self.CV: np.ndarray | None = None  # (n,) current violations
        self.pbest_X = self.pbest_F = self.pbest_CV = None
        self.grid: GridArchive | None = None
        self.archive_pop: Population | None = None
        # last generation's adaptive quantities, for inspection / logging
        self.w: float = w
        self.f_diff: float = float("nan")
        self.c1: np.ndarray | None = None
        self.c2: np.ndarray | None = None
        self.p_mut: float = 0.0
        self.n_mutated: int = 0

    def config(self) -> dict:
        """The constructor settings of this instance (JSON-friendly), e.g. for a results signature."""
        return dict(self._config, cls=type(self).__name__)

    @classmethod
    def paper(cls, pop_size: int = 100, **kwargs: Any) -> "IMOPSO":
        """The faithful configuration (``PAPER_CONFIG``), used for the paper's Table 2."""
        return cls(pop_size=pop_size, **{**PAPER_CONFIG, **kwargs})

    # ------------------------------------------------------------------ setup
    def setup(self, problem: Any, **kwargs: Any) -> "IMOPSO":
        """pymoo setup; picks the single- or multi-objective display when none was given."""
        if self._auto_output:
            self.output = SingleObjectiveOutput() if problem.n_obj == 1 else MultiObjectiveOutput()
        return super().setup(problem, **kwargs)

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        if problem.xl is None or problem.xu is None:
            raise ValueError("IMOPSO needs a box-bounded problem (xl, xu)")
        self.xl = np.asarray(problem.xl, dtype=float) * np.ones(problem.n_var)
        self.xu = np.asarray(problem.xu, dtype=float) * np.ones(problem.n_var)
        if not np.all(np.isfinite(self.xl) & np.isfinite(self.xu)):
            raise ValueError("IMOPSO needs finite bounds")
        self.v_max = self.max_velocity_rate * (self.xu - self.xl)
        self.t_max = self._resolve_t_max()
        n_div = self.n_div
        if n_div == "auto":  # ~30 cells along a 2-objective front, ~30^(1/(M-1)) per axis for M
            n_div = max(3, int(round(30.0 ** (1.0 / max(problem.n_obj - 1, 1)))))
        self.grid = GridArchive(
            self.archive_size,
            n_div=int(n_div),
            truncation=self._resolve_auto(self.archive_truncation, "grid", "distance", problem.n_obj),
            leaders=self._resolve_auto(self.leader_selection, "grid", "tournament", problem.n_obj),
            leader_x=self.leader_x,
            truncation_power=self.truncation_power,
            regrid=self.regrid,
            keep_extremes=self.keep_extremes,
            within_cube=self.within_cube,
            extreme_leaders=self.extreme_leaders,
        )

    @staticmethod
    def _resolve_auto(value: str, two: str, more: str, n_obj: int) -> str:
        """"auto": Coello's grid up to 2 objectives, the distance-based rule from 3 on."""
        if value != "auto":
            return value
        return two if n_obj <= 2 else more

    def _resolve_t_max(self) -> int:
        if self.t_max_param is not None:
            return max(2, int(self.t_max_param))
        term = self.termination
        if isinstance(term, MaximumGenerationTermination) and math.isfinite(term.n_max_gen):
            return max(2, int(term.n_max_gen))
        if isinstance(term, MaximumFunctionCallTermination) and math.isfinite(term.n_max_evals):
            return max(2, int(math.ceil(term.n_max_evals / self.pop_size)))
        return max(2, int(self.default_t_max))

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _arrays(pop: Population) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        X, F, CV = pop.get("X", "F", "CV")
        X = np.asarray(X, dtype=float)
        F = np.asarray(F, dtype=float)
        CV = np.asarray(CV, dtype=float).reshape(len(pop), -1)[:, 0]
        # NaN objectives are treated as infinitely bad and infeasible
        bad = ~np.all(np.isfinite(F), axis=1) | ~np.isfinite(CV)
        if bad.any():
            F = np.where(np.isfinite(F), F, np.inf)
            CV = np.where(bad, np.inf, CV)
        return X, F, CV

    def _update_archive(self, pop: Population, arrays: tuple | None = None) -> None:
        X, F, CV = self._arrays(pop) if arrays is None else arrays     # (the caller's, if it has them)
        old = self.archive_pop if self.archive_pop is not None else Population.empty()
        keep = self.grid.update(X, F, CV, self.random_state)
        merged = Population.merge(old, pop) if len(old) else pop
        self.archive_pop = merged[keep]

    # ------------------------------------------------------------------ pymoo hooks
    def _initialize_infill(self) -> Population:
        return self.sampling.do(self.problem, self.pop_size, random_state=self.random_state)

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        X, F, CV = self._arrays(infills)
        self.X, self.F, self.CV = X.copy(), F.copy(), CV.copy()
        self.V = np.zeros_like(X)  # Coello: velocities start at 0
        self.pbest_X, self.pbest_F, self.pbest_CV = X.copy(), F.copy(), CV.copy()
        self._update_archive(infills, (X, F, CV))

    def _infill(self) -> Population:
        rng = self.random_state
        n, n_var = self.X.shape
        t = int(self.n_iter)
        grid = self.grid

        # scalar fitness of the current swarm and its diversity
        arch_F = grid.F if grid.feasible else None
        phi = scalar_fitness(self.F, self.CV, arch_F)
        self.f_diff = fitness_diversity(phi)

        # inertia (eq. 22)
        if self.adaptive_inertia:
            self.w = adaptive_inertia_weight(
                self.f_diff, t, self.t_max, self.w_min, self.w_max, self.delta_w, self.inertia_rule
            )
        else:
            self.w = self.w_fixed

        # leaders (if nothing finite was ever evaluated, every particle follows its own memory)
        L = grid.X[grid.select_leaders(n, rng)] if len(grid) else self.pbest_X.copy()

        # flight coefficients (eqs. 23-24)
        if self.dynamic_coefficients:
            diag = float(np.linalg.norm(self.xu - self.xl))
            d_p = np.linalg.norm(self.X - self.pbest_X, axis=1) / diag
            d_g = np.linalg.norm(self.X - L, axis=1) / diag
            c1, c2 = flight_coefficients(
                d_p, d_g, phi, self.a1, self.a2, self.b1, self.b2, self.gamma_c, self.coefficient_shift
            )
        else:
            c1 = np.full(n, float(self.c1_fixed))
            c2 = np.full(n, float(self.c2_fixed))
        self.c1, self.c2 = c1, c2

        # velocity and position
        shape = (n, n_var) if self.random_factors == "dimension" else (n, 1)
        r1 = rng.random(shape)
        r2 = rng.random(shape)
        V = self.w * self.V + c1[:, None] * r1 * (self.pbest_X - self.X) + c2[:, None] * r2 * (L - self.X)
        if self.constriction:
            phi_c = c1 + c2
            chi = np.ones(n)
            big = phi_c > 4.0
            chi[big] = 2.0 / np.abs(2.0 - phi_c[big] - np.sqrt(phi_c[big] ** 2 - 4.0 * phi_c[big]))
            if self.constriction == "anneal":
                lam = min(max(t / self.t_max, 0.0), 1.0) ** self.anneal_power
                chi = 1.0 - lam * (1.0 - chi)
            V = chi[:, None] * V
        V = np.clip(V, -self.v_max, self.v_max)
        Xn = self.X + V
        low, high = Xn < self.xl, Xn > self.xu
        out = low | high
        Xn = np.clip(Xn, self.xl, self.xu)
        V = np.where(out, self.boundary_velocity * V, V)

        # mutation (eq. 25 or Coello)
        if self.adaptive_mutation:
            p = mutation_probability(t, self.t_max, self.eta)
            half_range = p * (self.xu - self.xl)
        else:
            p = coello_mutation_probability(t, self.t_max, self.mutation_rate)
            half_range = 0.5 * p * (self.xu - self.xl)
        p = max(p, self.mutation_floor)
        mutate = rng.random(n) < p
        self.p_mut = p
        self.n_mutated = int(mutate.sum())
        if self.n_mutated and self.mutation_operator == "polynomial":
            rows = np.flatnonzero(mutate)
            Xn[rows] = self._polynomial_mutation(Xn[rows], rng)
        elif self.n_mutated and self.mutation_operator == "leader":
            rows = np.flatnonzero(mutate)
            Xn[rows] = self._polynomial_mutation(L[rows], rng)
        elif self.n_mutated:
            rows = np.flatnonzero(mutate)
            dims = rng.integers(n_var, size=len(rows))
            x = Xn[rows, dims]
            lo = np.maximum(x - half_range[dims], self.xl[dims])
            hi = np.minimum(x + half_range[dims], self.xu[dims])
            Xn[rows, dims] = lo + rng.random(len(rows)) * (hi - lo)

        # leader perturbation: a share of the particles is placed at a polynomial mutation of its
        # leader (a local search around the archive, variable by variable)
        self.n_leader_mutated = 0
        if self.leader_mutation > 0.0 and len(grid) and self.problem.n_obj > 1:
            q = self.leader_mutation
            if self.leader_mutation_ramp:
                ramp = max(self.leader_ramp_end * self.t_max, min(self.leader_ramp_min, self.t_max))
                q *= min(max(t / ramp, 0.0), 1.0)
            rows = np.flatnonzero(~mutate & (rng.random(n) < q))
            if len(rows):
                P = L[rows]
                if self.leader_move == "sbx":
                    if self.leader_partner == "pbest":
                        B = self.pbest_X[rows]
                    else:
                        B = grid.X[grid.select_leaders(len(rows), rng)]
                    P = sbx(P, B, self.xl, self.xu, rng, self.sbx_eta)
                elif self.leader_move == "de":
                    A = grid.X[rng.integers(len(grid), size=len(rows))]
                    B = grid.X[rng.integers(len(grid), size=len(rows))]
                    P = de_move(P, A, B, self.xl, self.xu, rng)
                force = self.leader_move == "mutation" or self.leader_pm_force
                Xn[rows] = self._polynomial_mutation(P, rng, force_one=force)
                self.n_leader_mutated = len(rows)
                if self.leader_velocity == "zero":
                    V[rows] = 0.0
                elif self.leader_velocity == "move":
                    V[rows] = np.clip(Xn[rows] - self.X[rows], -self.v_max, self.v_max)
        src = mutate.astype(np.int8)
        if self.n_leader_mutated:
            src[rows] = 2
        self.move_source = src

        self.V = V
        return Population.new("X", Xn)

    def _polynomial_mutation(self, X: np.ndarray, rng: np.random.Generator, force_one: bool = True) -> np.ndarray:
        """Deb's polynomial mutation, every variable with probability 1 / n_var (at least one per
        row if ``force_one``), index ``mutation_eta_m`` (``optimise.leaders.polynomial_mutation``)."""
        return polynomial_mutation(X, self.xl, self.xu, rng, self.mutation_eta_m, force_one=force_one)

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None, "IMOPSO uses the ask-and-tell interface: infills are required"
        X, F, CV = self._arrays(infills)
        self.X, self.F, self.CV = X, F, CV

        # personal best: replace if the new position dominates, keep if dominated, else coin flip
        new_dom = constrained_dominates(F, CV, self.pbest_F, self.pbest_CV)
        old_dom = constrained_dominates(self.pbest_F, self.pbest_CV, F, CV)
        coin = self.random_state.random(len(F)) < 0.5
        repl = new_dom | (~old_dom & coin)
        if repl.any():
            idx = np.flatnonzero(repl)
            self.pbest_X[idx] = X[idx]
            self.pbest_F[idx] = F[idx]
            self.pbest_CV[idx] = CV[idx]

        self._update_archive(infills, (X, F, CV))

    def _set_optimum(self, **kwargs: Any) -> None:
        self.opt = self.archive_pop.copy() if self.archive_pop is not None else Population.empty()


class MOPSO(IMOPSO):
    """Classic MOPSO (Coello Coello et al. 2004): ``IMOPSO.paper()`` with the three improvements off.

    Fixed w = 0.4, c1 = c2 = 1.0 (Coello's values), Coello's mutation with rate 0.5.  Any IMOPSO
    keyword can be overridden.
    """

    def __init__(self, pop_size: int = 100, **kwargs: Any) -> None:
        kwargs.setdefault("adaptive_inertia", False)
        kwargs.setdefault("dynamic_coefficients", False)
        kwargs.setdefault("adaptive_mutation", False)
        for k, v in PAPER_CONFIG.items():
            kwargs.setdefault(k, v)
        super().__init__(pop_size=pop_size, **kwargs)
