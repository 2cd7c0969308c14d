"""Assemble MuJoCo models from the MJCF files with ``mujoco.MjSpec``.

A batch of N candidates is N copies of a vehicle unit attached into one model (prefix ``c<i>/``),
side by side and without contacts between copies. The unit's physical values are overwritten from
the parameter dataclasses, so the dataclasses are the single source of truth and the MJCF carries
the paper's values as documented defaults.

Only this module and :mod:`hps_mujoco.passive` / :mod:`hps_mujoco.rollout` import MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np

from .params import ParameterError, QuarterVehicleParams

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
COPY_SPACING_M = 3.0  # lateral spacing of the copies in a batch, m (visual only)
SHARED_PREFIX = "road/"  # name prefix of the road plate shared by all copies of a plate batch

# Pipeline stages the plate model does not use (no contacts, constraints, actuators or joint
# damping). Skipping them halves the cost of mj_step for a batch (measured: 40 -> 20 us for
# 50 copies with Euler). Sensors are only needed for RK4, whose final qacc is not the
# acceleration at the start of the step; the rollout reads qacc otherwise.
_D = mujoco.mjtDisableBit
PLATE_DISABLE = (_D.mjDSBL_CONSTRAINT | _D.mjDSBL_CONTACT | _D.mjDSBL_EULERDAMP | _D.mjDSBL_ACTUATION
                 | _D.mjDSBL_REFSAFE | _D.mjDSBL_FILTERPARENT | _D.mjDSBL_MIDPHASE)


def mjcf_path(name: str) -> Path:
    """Absolute path of a file shipped in the ``mjcf`` package directory."""
    return Path(str(resources.files("mjcf").joinpath(name)))


def copy_prefix(i: int) -> str:
    """Name prefix of copy ``i`` in a batch model."""
    return f"c{i}/"


@dataclass(frozen=True)
class PlateBatchLayout:
    """Where each copy's quantities live in the compiled batch model; arrays of shape (n,), int.

    road_qpos / road_dof: the plate joint; sprung_dof / unsprung_dof: body and wheel joints;
    strut_tendon / tire_tendon: tendon ids; tire_stiffness N/m and tire_spring_length m per copy;
    accelerometer_z: sensordata index of the body accelerometer's vertical reading (m/s^2, + g at rest);
    strut_length_sensor / strut_rate_sensor / tire_length_sensor: sensordata indices of the tendon
    sensors (m, m/s, m), which RK4 evaluates at the start of the step.
    """

    n: int
    road_qpos: np.ndarray
    road_dof: np.ndarray
    sprung_qpos: np.ndarray
    unsprung_qpos: np.ndarray
    sprung_dof: np.ndarray
    unsprung_dof: np.ndarray
    strut_tendon: np.ndarray
    tire_tendon: np.ndarray
    tire_stiffness: np.ndarray
    tire_spring_length: np.ndarray
    accelerometer_z: np.ndarray
    strut_length_sensor: np.ndarray
    strut_rate_sensor: np.ndarray
    tire_length_sensor: np.ndarray


def check_timestep(dt: float) -> float:
    """Validate a time step in s: finite, 1e-6 <= dt <= 0.01."""
    try:
        v = float(dt)
    except (TypeError, ValueError):
        raise ParameterError(f"dt must be a number (s), got {dt!r}") from None
    if not (np.isfinite(v) and 1e-6 <= v <= 0.01):
        raise ParameterError(f"dt = {dt!r} s is outside the allowed range [1e-06, 0.01]")
    return v


def check_integrator(name: str) -> int:
    """MuJoCo integrator enum for ``euler``, ``implicitfast`` or ``rk4``."""
    try:
        return INTEGRATORS[name]
    except KeyError:
        raise ParameterError(f"integrator = {name!r} is not one of {sorted(INTEGRATORS)}") from None


def _vehicle_unit(vehicle: QuarterVehicleParams) -> mujoco.MjSpec:
    """One quarter vehicle (mjcf/quarter_vehicle.xml) with the masses of ``vehicle``."""
    spec = mujoco.MjSpec.from_file(str(mjcf_path("quarter_vehicle.xml")))
    spec.geom("sprung_body").mass = vehicle.sprung_mass
    spec.geom("wheel").mass = vehicle.unsprung_mass
    return spec


def build_plate_batch(vehicles: Sequence[QuarterVehicleParams], dt: float = 1e-3,
                      integrator: str = "rk4") -> tuple[mujoco.MjModel, PlateBatchLayout]:
    """Compile N = len(vehicles) quarter vehicles standing on one actuated road plate.

    Every copy sees the same road, so the copies share the plate of ``mjcf/plate_road.xml`` (one
    prescribed joint instead of N: a third fewer degrees of freedom). Each copy ``c<i>/`` is
    ``mjcf/quarter_vehicle.xml`` plus its own tire: a copy of plate_road.xml's ``tire`` tendon
    (stiffness kt and spring length (ms + mu) g / kt from ``vehicles[i]``) between its wheel and
    the plate, with its ``tire_length`` sensor. Returns the model (gravity from the first vehicle,
    time step ``dt`` s) and its layout. Unused pipeline stages are disabled
    (:data:`PLATE_DISABLE`); sensors run only with RK4.
    """
    if len(vehicles) == 0:
        raise ParameterError("a batch needs at least one candidate (n >= 1)")
    g = vehicles[0].gravity
    if any(v.gravity != g for v in vehicles):
        raise ParameterError("QuarterVehicleParams.gravity must be the same for every copy of a batch")
    n = len(vehicles)
    scene = mujoco.MjSpec.from_file(str(mjcf_path("batch_scene.xml")))
    scene.option.timestep = check_timestep(dt)
    scene.option.integrator = check_integrator(integrator)
    scene.option.gravity = [0.0, 0.0, -g]
    scene.option.disableflags = PLATE_DISABLE | (0 if integrator == "rk4" else _D.mjDSBL_SENSOR)
    road = mujoco.MjSpec.from_file(str(mjcf_path("plate_road.xml")))
    template = road.tendon("tire")
    plate = scene.worldbody.add_frame(pos=[COPY_SPACING_M * (n - 1) / 2, 0.0, 0.0]).attach_body(
        road.body("road_plate"), SHARED_PREFIX, "")
    plate.first_geom().size = [COPY_SPACING_M * n / 2, 0.6, 0.02]     # one plate under every copy
    for i, vehicle in enumerate(vehicles):
        p = copy_prefix(i)
        frame = scene.worldbody.add_frame(pos=[COPY_SPACING_M * i, 0.0, 0.0])
        scene.attach(_vehicle_unit(vehicle), frame=frame, prefix=p)
        length = vehicle.static_tire_load / vehicle.tire_stiffness
        tire = scene.add_tendon(name=p + "tire", stiffness=[vehicle.tire_stiffness, 0.0, 0.0],
                                springlength=[length, length], damping=template.damping)
        tire.wrap_joint(p + "unsprung_z", 1.0)
        tire.wrap_joint(SHARED_PREFIX + "road_z", -1.0)
        scene.add_sensor(name=p + "tire_length", type=mujoco.mjtSensor.mjSENS_TENDONPOS,
                         objtype=mujoco.mjtObj.mjOBJ_TENDON, objname=p + "tire")
    from .passive import compile_spec   # (passive imports this module)
    model = compile_spec(scene)

    road = np.full(n, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, SHARED_PREFIX + "road_z"))
    return model, PlateBatchLayout(**layout_fields(model, n, road))


def copy_ids(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, n: int) -> np.ndarray:
    """Ids (n,) of each copy's element ``c<i>/name`` of type ``kind``."""
    return np.array([mujoco.mj_name2id(model, kind, copy_prefix(i) + name) for i in range(n)])


def layout_fields(model: mujoco.MjModel, n: int, road_joints: np.ndarray) -> dict:
    """The :class:`PlateBatchLayout` fields of a compiled batch whose copies carry the vehicle of
    quarter_vehicle.xml and a ``tire`` tendon; ``road_joints`` (n,) are the prescribed joints
    under the tires (one shared plate, or one patch per copy)."""
    J = mujoco.mjtObj.mjOBJ_JOINT
    js, ju = copy_ids(model, J, "sprung_z", n), copy_ids(model, J, "unsprung_z", n)
    tire = copy_ids(model, mujoco.mjtObj.mjOBJ_TENDON, "tire", n)
    return dict(
        n=n, road_qpos=model.jnt_qposadr[road_joints].copy(), road_dof=model.jnt_dofadr[road_joints].copy(),
        sprung_qpos=model.jnt_qposadr[js].copy(), unsprung_qpos=model.jnt_qposadr[ju].copy(),
        sprung_dof=model.jnt_dofadr[js].copy(), unsprung_dof=model.jnt_dofadr[ju].copy(),
        strut_tendon=copy_ids(model, mujoco.mjtObj.mjOBJ_TENDON, "strut", n), tire_tendon=tire,
        tire_stiffness=model.tendon_stiffness[tire].copy(),
        tire_spring_length=model.tendon_lengthspring[tire, 0].copy(),
        **sensor_indices(model, n))


def sensor_indices(model: mujoco.MjModel, n: int) -> dict[str, np.ndarray]:
    """sensordata indices of each copy's accelerometer (vertical axis) and tendon sensors."""
    def adr(name: str) -> np.ndarray:
        return model.sensor_adr[[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, copy_prefix(i) + name)
                                 for i in range(n)]].copy()
    return {"accelerometer_z": adr("sprung_accelerometer") + 2, "strut_length_sensor": adr("strut_length"),
            "strut_rate_sensor": adr("strut_rate"), "tire_length_sensor": adr("tire_length")}


def as_index(idx: np.ndarray) -> slice | np.ndarray:
    """A basic slice equivalent to the integer array ``idx`` when it is an arithmetic progression
    (views are much cheaper than fancy indexing in the per-step hot path), else ``idx`` itself."""
    idx = np.asarray(idx)
    if idx.size == 1 or np.all(idx == idx[0]):     # one element (e.g. a plate shared by all copies)
        return slice(int(idx[0]), int(idx[0]) + 1)
    step = int(idx[1] - idx[0])
    if step > 0 and np.all(np.diff(idx) == step):
        return slice(int(idx[0]), int(idx[-1]) + 1, step)
    return idx
