"""Stepping MuJoCo: many simulations at once through :mod:`mujoco.batch`, in chunks.

:func:`rollout` steps a batch once per command sample and records, for every sample, the
state and the site and body poses *of that state* (MuJoCo's derived fields after a step
describe the state before it: the records shift by one). Divergence: a step that raises
any MuJoCo warning (bad qacc, bad qpos, full contact buffers, ...) stops the batch;
:class:`~kinsim.errors.SimulationError` then names the simulation time and the joint
MuJoCo reported.
"""

from __future__ import annotations

import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.errors import SimulationError
from kinsim.model import jit
from kinsim.model.transforms import FloatArray
from kinsim.physics.engine import mujoco

_TIME = int(mujoco.mjtState.mjSTATE_TIME)
_FORCES = ("actuator_force", "qfrc_actuator", "qfrc_gravcomp")
CHUNK = 4096
"""Steps per ``mujoco.batch`` rollout call: at least a streamed run's largest piece
(:data:`kinsim.scenario.stream.CHUNK_STEPS`), which then steps in one call, with no
second thread to start for its records (a third thread beside a run's two, on a piece's
few ms)."""


def warning_names() -> list[str]:
    """MuJoCo's warning names in ``mjtWarning`` order."""
    n = int(mujoco.mjtWarning.mjNWARNING)
    return [mujoco.mjtWarning(i).name for i in range(n)]


@dataclass(frozen=True)
class Rollout:
    """Raw records of :func:`rollout`, one row per sample, all of the model's dofs."""

    qpos: FloatArray
    """``(B, T, nq)``."""
    qvel: FloatArray
    """``(B, T, nv)``."""
    site_poses: FloatArray
    """``(B, T, nsite, 4, 4)`` of the requested sites."""
    body_poses: FloatArray
    """``(B, T, nbody, 4, 4)`` of the requested bodies."""
    actuator_force: FloatArray
    """``(B, T, nu)`` each actuator's force before the joints' limits clamp their sum."""
    qfrc_actuator: FloatArray
    """``(B, T, nv)`` the joint forces the actuators apply (gravity compensation routed
    through them included), after the joints' limits."""
    qfrc_gravcomp: FloatArray
    """``(B, T, nv)`` the gravity compensation the actuators carry."""


def rollout(
    b: Any,
    t: FloatArray,
    dt: float,
    qpos0: FloatArray,
    qvel0: FloatArray,
    ctrl: FloatArray,
    site_ids: np.ndarray,
    body_ids: np.ndarray,
) -> Rollout:
    """Step a :class:`mujoco.batch.Batch` once per sample and record poses of each sample.

    Args:
        b: The batch (``site_xpos``, ``site_xmat``, ``xpos``, ``xmat`` bound beforehand).
        t: ``(T,)`` sample times [s].
        dt: The model's timestep [s].
        qpos0: ``(B, nq)`` initial positions; ``qvel0``: ``(B, nv)`` initial velocities.
        ctrl: ``(B, T, nu)`` controls (servo setpoints, then feed-forward torques).
        site_ids: Sites to record; ``body_ids``: bodies to record.

    Returns:
        Poses and states, every row at the same sample.

    Raises:
        SimulationError: a simulation raised a MuJoCo warning.
    """
    stepper = Stepper(b, float(t[0]), dt, qpos0, qvel0, site_ids, body_ids)
    return stepper.advance(t, ctrl, final=True)


class Stepper:
    """A rollout taken in pieces: :meth:`advance` steps the samples it is given and
    returns their records, keeping the state of the next sample for the next call.

    Stepping a path in pieces gives the same numbers, bit for bit, as stepping it at
    once: MuJoCo steps one state after the other either way.
    """

    def __init__(
        self,
        b: Any,
        t0: float,
        dt: float,
        qpos0: FloatArray,
        qvel0: FloatArray,
        site_ids: np.ndarray,
        body_ids: np.ndarray,
    ) -> None:
        self._b, self._dt = b, dt
        self._sites, self._bodies = _as_index(site_ids), _as_index(body_ids)
        self._nsite, self._nbody = len(site_ids), len(body_ids)
        b.reset(stage=int(mujoco.mjtStage.mjSTAGE_NONE))
        b.bind("time")[:] = t0
        b.bind("qpos")[:] = qpos0
        b.bind("qvel")[:] = qvel0
        # The state of the next sample to be returned (MuJoCo already holds it).
        self._qpos = np.array(qpos0, dtype=float)
        self._qvel = np.array(qvel0, dtype=float)

    @property
    def batch(self) -> Any:
        """The :class:`mujoco.batch.Batch` being stepped."""
        return self._b

    def advance(self, t: FloatArray, ctrl: FloatArray, final: bool) -> Rollout:
        """Records of the samples ``t`` ``(n,)`` from their controls ``(B, n, nu)``: one
        step per sample, but none after the last sample of the path (``final``), whose
        poses and forces are computed without a step."""
        b = self._b
        m = b.model
        nsim, n = ctrl.shape[0], t.size
        sites, bodies = self._sites, self._bodies
        site = np.empty((nsim, n, self._nsite, 4, 4))
        body = np.empty((nsim, n, self._nbody, 4, 4))
        # One row more than returned: the state after the last step is the next sample's.
        qpos = np.empty((nsim, n + 1, m.nq))
        qvel = np.empty((nsim, n + 1, m.nv))
        force = np.empty((nsim, n, m.nu))
        frc_act = np.empty((nsim, n, m.nv))
        frc_grav = np.empty((nsim, n, m.nv))
        qpos[:, 0], qvel[:, 0] = self._qpos, self._qvel
        steps = n - 1 if final else n
        if steps > 0:
            control = ctrl[:, :steps]
            spec = int(mujoco.mjtState.mjSTATE_CTRL)
            fields = (_TIME, "qpos", "qvel", "site_xpos", "site_xmat", "xpos", "xmat", *_FORCES)

            def fill(start: int, stop: int, rec: dict[Any, FloatArray]) -> None:
                force[:, start:stop] = rec["actuator_force"]
                frc_act[:, start:stop] = rec["qfrc_actuator"]
                frc_grav[:, start:stop] = rec["qfrc_gravcomp"]
                _fill_poses(
                    site[:, start:stop],
                    rec["site_xpos"][:, :, sites],
                    rec["site_xmat"][:, :, sites],
                )
                _fill_poses(
                    body[:, start:stop], rec["xpos"][:, :, bodies], rec["xmat"][:, :, bodies]
                )

            if steps <= CHUNK:
                # One call (a streamed run's piece): no second thread to start.
                rec = b.rollout(steps, control=control, control_spec=spec, record=fields)
                for i in range(nsim):
                    _raise_on_warning(b, i, rec[_TIME][i, :, 0], t, self._dt)
                qpos[:, 1 : steps + 1] = rec["qpos"]
                qvel[:, 1 : steps + 1] = rec["qvel"]
                fill(0, steps, rec)
                steps = 0
            # Step in chunks: while MuJoCo steps one chunk (without the GIL), a second
            # thread turns the previous chunk's records into 4x4 poses.
            with ThreadPoolExecutor(max_workers=1) as pool:
                jobs = []
                for start in range(0, steps, CHUNK):
                    stop = min(start + CHUNK, steps)
                    rec = b.rollout(
                        stop - start,
                        control=control[:, start:stop],
                        control_spec=spec,
                        record=fields,
                    )
                    for i in range(nsim):
                        _raise_on_warning(b, i, rec[_TIME][i, :, 0], t[start:], self._dt)
                    # Row k of the records holds the state after step k and the poses
                    # computed during step k, i.e. at the state of sample k: the states
                    # shift by one.
                    qpos[:, start + 1 : stop + 1] = rec["qpos"]
                    qvel[:, start + 1 : stop + 1] = rec["qvel"]
                    jobs.append(pool.submit(fill, start, stop, rec))
                for job in jobs:
                    job.result()
        if final:
            # The last sample's poses and forces: the whole forward pass at the final
            # states, under the last sample's controls.
            b.bind("ctrl")[:] = ctrl[:, -1]
            b.forward()
            _fill_poses(site[:, -1], b.site_xpos[:, sites], b.site_xmat[:, sites])
            _fill_poses(body[:, -1], b.xpos[:, bodies], b.xmat[:, bodies])
            force[:, -1] = b.actuator_force
            frc_act[:, -1] = b.qfrc_actuator
            frc_grav[:, -1] = b.qfrc_gravcomp
        self._qpos, self._qvel = qpos[:, n].copy(), qvel[:, n].copy()
        return Rollout(
            qpos=qpos[:, :n],
            qvel=qvel[:, :n],
            site_poses=site,
            body_poses=body,
            actuator_force=force,
            qfrc_actuator=frc_act,
            qfrc_gravcomp=frc_grav,
        )


def _as_index(ids: np.ndarray) -> slice | np.ndarray:
    """A slice for consecutive ids (a view, no copy), else the ids themselves."""
    if ids.size and np.array_equal(ids, np.arange(ids[0], ids[0] + ids.size)):
        return slice(int(ids[0]), int(ids[0]) + ids.size)
    return ids


def _fill_poses(out: FloatArray, xpos: FloatArray, xmat: FloatArray) -> None:
    """Write ``(..., 3)`` positions and ``(..., 9)`` rotations into ``out[..., 4, 4]``."""
    kernel = _compiled_fill() if out.ndim == 5 else None
    if kernel is not None:
        kernel(out, xpos, xmat)
        return
    out[..., :3, :3] = xmat.reshape((*xmat.shape[:-1], 3, 3))
    out[..., :3, 3] = xpos
    out[..., 3, :3] = 0.0
    out[..., 3, 3] = 1.0


def _fill_records(out: FloatArray, xpos: FloatArray, xmat: FloatArray) -> None:
    """:func:`_fill_poses` of records ``(B, T, K, ...)``, one pose after the other (the
    same copies; numpy's strided 3x3 assignments cost ~7x more on a piece)."""
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            for s in range(out.shape[2]):
                o, m, p = out[i, j, s], xmat[i, j, s], xpos[i, j, s]
                o[0, 0], o[0, 1], o[0, 2], o[0, 3] = m[0], m[1], m[2], p[0]
                o[1, 0], o[1, 1], o[1, 2], o[1, 3] = m[3], m[4], m[5], p[1]
                o[2, 0], o[2, 1], o[2, 2], o[2, 3] = m[6], m[7], m[8], p[2]
                o[3, 0], o[3, 1], o[3, 2], o[3, 3] = 0.0, 0.0, 0.0, 1.0


_fill_kernel: list[Any] = []
_fill_lock = threading.Lock()


def _compiled_fill() -> Any:
    """:func:`_fill_records` compiled, once numba is loaded (by whatever loaded it: a run's
    kernels); None before, and where kernels run interpreted. Stepping alone never loads
    numba (``kinsim check``, ``kinsim build``)."""
    if _fill_kernel:
        return _fill_kernel[0]
    if "numba" not in sys.modules or jit.interpreted():
        return None
    with _fill_lock:
        if not _fill_kernel:
            # nogil: the chunked rollout fills poses on a second thread while MuJoCo steps.
            _fill_kernel.append(jit.njit(cache=True, nogil=True)(_fill_records))
    return _fill_kernel[0]


def _raise_on_warning(b: Any, sim: int, rec_time: FloatArray, t: FloatArray, dt: float) -> None:
    """Raise :class:`SimulationError` if simulation ``sim`` of the batch warned."""
    counts = b.warning[sim, :, 1]
    if not np.any(counts > 0):
        return
    model = b.model
    w = int(np.argmax(counts > 0))
    info = int(b.warning[sim, w, 0])
    # The batch stops a simulation at the step whose warning counters rose (MuJoCo has
    # reset it), so the recorded time stops advancing by one step there.
    times = np.concatenate([t[:1], rec_time])
    bad = np.nonzero(np.abs(np.diff(times) - dt) > 1e-6 * dt)[0]
    step = int(bad[0]) if bad.size else len(rec_time) - 1
    when = float(t[0] + step * dt)
    name = warning_names()[w]
    joint = ""
    if name in ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS") and 0 <= info < model.nv:
        jid = int(model.dof_jntid[info])
        if name == "mjWARN_BADQPOS":
            jid = int(np.searchsorted(model.jnt_qposadr, info, side="right") - 1)
        joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, jid) or ""
    where = f" at joint {joint}" if joint else ""
    which = f" (trajectory {sim})" if b.nsim > 1 else ""
    raise SimulationError(
        f"MuJoCo {name} at t = {when:.6g} s{where}{which}: the simulation diverged; "
        "lower SimSettings.timestep or bandwidth, or check the commands",
        when,
        joint,
        name,
    )
