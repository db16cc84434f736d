"""Closed-form IK chosen by the geometry of the arm, never by the robot's name.

Planar arms (3R, RPR) are recognised from the table brought to the modified convention
(:mod:`kinsim.ik.closed_form.planar`); 6-joint arms from their joint-axis lines at the zero
configuration (:mod:`kinsim.ik.closed_form.poe`), whatever convention, signs and offsets the table
is written in, and solved by compiled subproblem decomposition
(:mod:`kinsim.ik.closed_form.geometric`). The result is cached per chain.
"""

from __future__ import annotations

import weakref

from kinsim.ik.closed_form import planar
from kinsim.ik.closed_form.families import ClosedForm
from kinsim.ik.closed_form.poe import axes_of, fits
from kinsim.model.chain import SerialChain

_CACHE: weakref.WeakKeyDictionary[SerialChain, ClosedForm | None] = weakref.WeakKeyDictionary()


def closed_form(chain: SerialChain) -> ClosedForm | None:
    """The closed form for ``chain``'s geometry, or None (then IK is numeric)."""
    try:  # one lookup: a single-pose IK call asks each time
        return _CACHE[chain]
    except KeyError:
        pass
    found = planar.match(chain.table.to_modified())
    if found is None and chain.dof == 6 and fits(axes_of(chain)):
        # Imported here: the compiled solver loads numba (about half a second), which a
        # forward-kinematics command or a planar arm never needs.
        from kinsim.ik.closed_form import geometric

        found = geometric.match(chain)
    _CACHE[chain] = found
    return found


def complete_form(chain: SerialChain) -> ClosedForm | None:
    """The complete algebraic solver of a 6R arm outside the families
    (:mod:`kinsim.ik.general_6r.solver`: every solution, up to 16), or None (then IK is numeric).
    Not a closed form: path tracking and branch maps keep to :func:`closed_form`."""
    if chain.dof != 6 or any(chain.prismatic) or closed_form(chain) is not None:
        return None
    # Imported here: see closed_form (the solver polishes with the compiled LM).
    from kinsim.ik.general_6r import solver as general_6r

    return general_6r.match(chain)
