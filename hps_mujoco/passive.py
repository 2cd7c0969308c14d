"""Scoped MuJoCo passive callbacks and the vectorised strut-force handler.

``mujoco.set_mjcb_passive`` is process-wide. :func:`passive_forces` installs one dispatcher for
the duration of a ``with`` block and routes each call to the handler registered for that
``MjData`` (by address), so two models or two rollouts in one process never receive each other's
forces; calls for unregistered data go to whatever callback was installed before. On exit the
previous callback is restored.

MuJoCo 4 cannot compile a model while a Python passive callback is installed (the compiler runs
the pipeline on a model that has no Python wrapper, and the binding raises). :func:`compile_spec`
therefore compiles with the callback cleared; it waits until no other thread is inside a rollout,
and no rollout can start while it compiles, so no step ever runs without its forces.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager
from typing import Callable, Iterator

import mujoco
import numpy as np

from .model import as_index
from .strut import StrutCoefficients, StrutForceKernel

Handler = Callable[[mujoco.MjModel, mujoco.MjData], None]

_cond = threading.Condition(threading.RLock())
_handlers: dict[int, Handler] = {}
_owners: dict[int, int] = {}          # MjData address -> thread that registered it
_previous: Handler | None = None


def _dispatch(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    handler = _handlers.get(d._address)
    if handler is not None:
        handler(m, d)
    elif _previous is not None:
        _previous(m, d)


def _direct(key: int, handler: Handler) -> Handler:
    """The installed callback while one handler is registered: an address check instead of the
    dictionary dispatch (this runs every step)."""
    def callback(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if d._address == key:
            handler(m, d)
        else:
            _dispatch(m, d)
    return callback


def _install() -> None:
    # called with _cond held whenever the set of handlers changes
    if len(_handlers) == 1:
        (key, handler), = _handlers.items()
        # a handler that checks the address itself needs no wrapper (one Python call less per step)
        mujoco.set_mjcb_passive(handler if getattr(handler, "data_address", None) == key else _direct(key, handler))
    elif _handlers:
        mujoco.set_mjcb_passive(_dispatch)


@contextmanager
def passive_forces(data: mujoco.MjData, handler: Handler) -> Iterator[None]:
    """Route MuJoCo's passive callback to ``handler`` for ``data`` while the block runs."""
    global _previous
    key = data._address
    with _cond:
        if key in _handlers:
            raise RuntimeError("this MjData already has a passive handler registered")
        if not _handlers:
            _previous = mujoco.get_mjcb_passive()
        _handlers[key] = handler
        _owners[key] = threading.get_ident()
        _install()
    try:
        yield
    finally:
        with _cond:
            _handlers.pop(key, None)
            _owners.pop(key, None)
            if not _handlers:
                mujoco.set_mjcb_passive(_previous)
                _previous = None
            else:
                _install()
            _cond.notify_all()


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """``spec.compile()`` with the process-wide passive callback cleared (see the module docstring)."""
    me = threading.get_ident()
    with _cond:
        _cond.wait_for(lambda: all(t == me for t in _owners.values()))
        installed = mujoco.get_mjcb_passive()
        mujoco.set_mjcb_passive(None)
        try:
            return spec.compile()
        finally:
            mujoco.set_mjcb_passive(installed)


def fixed_tendon_terms(model: mujoco.MjModel, tendon_ids: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """For fixed tendons with the same number k of joints: k pairs (dof index (n,), coefficient (n,)).

    The tendon length is sum_j coef_j q_j, so a tendon force f adds coef_j f to dof j.
    """
    counts = {int(model.tendon_num[t]) for t in tendon_ids}
    if len(counts) != 1:
        raise ValueError("all strut tendons must have the same number of joints")
    k = counts.pop()
    terms = []
    for j in range(k):
        adr = model.tendon_adr[tendon_ids] + j
        if np.any(model.wrap_type[adr] != mujoco.mjtWrap.mjWRAP_JOINT):
            raise ValueError("strut tendons must be fixed tendons (joint wraps only)")
        dof = model.jnt_dofadr[model.wrap_objid[adr]]
        terms.append((dof.astype(int), model.wrap_prm[adr].astype(float)))
    return terms


# The strut force applied is clipped to this bound: it then stays bounded even if a candidate
# diverges, so its state cannot run away exponentially and reset the whole MjData (which would
# ruin the other candidates of the batch). 1e8 N is ~1000x the static load; a real rollout never
# comes near it, and a diverging one is flagged unstable by the rollout.
FORCE_CLIP_N = 1e8


class StrutHandler:
    """Adds the strut forces of all candidates to ``qfrc_passive`` in one vectorised call.

    Struts are fixed tendons whose length is the strut *extension*; deflection (compression) is
    ``rest_length - length``. Optionally makes fixed-tendon tires unilateral by cancelling their
    pull when stretched past their spring length (the tire then carries no load).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, strut_tendons: np.ndarray,
                 rest_length: np.ndarray, coeffs: StrutCoefficients,
                 unilateral_tires: np.ndarray | None = None, prescribed_dofs: np.ndarray | None = None) -> None:
        if coeffs.n != len(strut_tendons):
            raise ValueError(f"{coeffs.n} strut coefficient sets for {len(strut_tendons)} strut tendons")
        self.coeffs = coeffs
        self.data_address = data._address
        self._kernel = StrutForceKernel(coeffs, rest_length)
        n = coeffs.n
        self._f_lo, self._f_hi = np.full(n, -FORCE_CLIP_N), np.full(n, FORCE_CLIP_N)
        self._clip = np._core.umath.clip
        sel = as_index(strut_tendons)
        self._length = data.ten_length[sel]       # views into MjData: no copies in the hot path
        self._velocity = data.ten_velocity[sel]
        self._terms = [(data.qfrc_passive[as_index(dof)], coef) for dof, coef in
                       fixed_tendon_terms(model, np.asarray(strut_tendons))]
        self._pair = None
        if len(self._terms) == 2:
            (qa, ca), (qb, cb) = self._terms
            if np.all(ca == 1.0) and np.all(cb == -1.0):
                self._pair = (qa, qb)
            elif np.all(ca == -1.0) and np.all(cb == 1.0):
                self._pair = (qb, qa)
        # prescribed joints (road plate, tire patches) keep only their gravity compensation: the
        # tire springs' reaction on them is removed, so inside a multi-stage (RK4) step they move
        # exactly on the straight line the rollout set, whatever the other candidates' forces
        # (single-stage integrators need nothing: the rollout resets them before every step)
        self._prescribed = None
        if prescribed_dofs is not None and len(prescribed_dofs):
            sel_p = as_index(np.unique(prescribed_dofs))
            self._prescribed = (data.qfrc_passive[sel_p], data.qfrc_gravcomp[sel_p])
        self._tires = None
        if unilateral_tires is not None and len(unilateral_tires):
            t = np.asarray(unilateral_tires)
            # a joint shared by several tires (the batch's road plate) takes the sum of their forces
            terms = [(data.qfrc_passive[as_index(dof)], coef, len(set(dof.tolist())) < len(dof))
                     for dof, coef in fixed_tendon_terms(model, t)]
            self._tires = (data.ten_length[as_index(t)], model.tendon_lengthspring[t, 0].copy(),
                           model.tendon_stiffness[t].copy(), terms)

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if d._address != self.data_address:      # installed directly: forward anything else
            _dispatch(m, d)
            return
        f = self._kernel.from_length(self._length, self._velocity)
        self._clip(f, self._f_lo, self._f_hi, out=f)
        if self._pair is not None:          # the usual strut: +1 on one joint, -1 on the other
            plus, minus = self._pair
            plus += f
            minus -= f
        else:
            for qf, coef in self._terms:
                qf += coef * f
        if self._tires is not None:
            length, spring_length, k, terms = self._tires
            pull = k * np.maximum(length - spring_length, 0.0)   # cancels the spring's pull
            for qf, coef, shared in terms:
                qf += (coef * pull).sum() if shared else coef * pull
        if self._prescribed is not None:
            passive, gravcomp = self._prescribed
            passive[:] = gravcomp
