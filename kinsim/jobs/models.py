"""Models shared by the runs of one batch: each model file loaded once, each compiled
model built once.

A batch of runs (``kinsim run`` of a suite, a sweep's variants in a worker) names the
same robots again and again. Within :func:`shared_models`, :func:`simulation` builds one
compiled :class:`~kinsim.physics.harness.Simulation` per plant and obstacles
and gives each scenario a copy under its own settings
(:meth:`~kinsim.physics.harness.Simulation.with_settings`: the same model, field for
field, as one built anew; ~1 ms against ~85 to write and compile a model and its
collision twin), and :func:`kinsim.ik.robot.load_mechanism` loads each model file once
(:func:`kinsim.ik.robot.shared_mechanisms`: ~14 ms a PUMA 560 scenario, its table read
and its closed form matched).

The scope is the calling thread's context: the runs of a batch take their turns on it,
and a model is never stepped from two threads at once (a thread started inside it shares
nothing). Outside it every call builds its own, as a Python user's threads may. A worker
of ``kinsim run -j`` or of a sweep shares for its whole life (:func:`share_for_good`).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import TYPE_CHECKING

from kinsim.ik.robot import share_mechanisms_for_good, shared_mechanisms
from kinsim.model.mechanism import Mechanism, kind_name

if TYPE_CHECKING:  # MuJoCo loads where a model is first built
    from kinsim.physics.harness import Simulation
    from kinsim.scenario.spec import Scenario

KEPT = 8
"""Compiled models a batch keeps (a few MB each); the oldest goes first."""

_SIMS: ContextVar[dict[object, Simulation] | None] = ContextVar(
    "kinsim_shared_simulations", default=None
)


@contextmanager
def shared_models() -> Iterator[None]:
    """Share model files and compiled models among the runs begun in this context (see
    the module)."""
    token = _SIMS.set({})
    try:
        with shared_mechanisms():
            yield
    finally:
        _SIMS.reset(token)


def share_for_good() -> None:
    """:func:`shared_models` for the rest of the calling thread's life: a worker
    process's tasks (a suite's runs, a sweep's batches) take their turns on its main
    thread."""
    if _SIMS.get() is None:
        _SIMS.set({})
    share_mechanisms_for_good()


def _plant(mech: Mechanism) -> object | None:
    """What a compiled model of ``mech`` depends on, exactly (its kind, its model's text
    and its file), or None where kinsim cannot tell (a user's IK function wrapped round
    it: :attr:`~kinsim.model.mechanism.Mechanism.model_text`)."""
    text = mech.model_text
    if text is None:
        return None
    return (kind_name(mech), text, str(getattr(mech, "source", None)))


def simulation(sc: Scenario) -> Simulation:
    """The compiled model a run of ``sc`` steps: shared within :func:`shared_models`
    (see the module), else its own."""
    from kinsim.physics.harness import Simulation

    sims = _SIMS.get()
    plant = _plant(sc.simulated)
    if sims is None or plant is None:
        return Simulation(sc.simulated, sc.sim, sc.obstacles)
    key = (plant, sc.obstacles)
    base = sims.get(key)
    if base is None:
        base = Simulation(sc.simulated, sc.sim, sc.obstacles)
        if len(sims) >= KEPT:
            del sims[next(iter(sims))]
        sims[key] = base
    return base.with_settings(sc.sim)
