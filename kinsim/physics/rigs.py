"""The rig of each mechanism kind: :func:`rig_for`.

One table from a mechanism's ``kind`` to the class that knows its MuJoCo side; nothing
else in kinsim asks which concrete kind a mechanism is.
"""

from __future__ import annotations

from typing import Any

from kinsim.errors import ParameterError
from kinsim.model.mechanism import Mechanism
from kinsim.physics.rig import Rig
from kinsim.physics.rig_fivebar import FiveBarRig
from kinsim.physics.rig_quadruped import QuadrupedRig
from kinsim.physics.rig_serial import SerialRig

_RIGS: dict[str, Any] = {"serial": SerialRig, "fivebar": FiveBarRig, "quadruped": QuadrupedRig}


def rig_for(mechanism: Mechanism) -> Rig:
    """The rig of ``mechanism`` (by its ``kind``)."""
    try:
        make = _RIGS[mechanism.kind]
    except KeyError:
        raise ParameterError(
            "mechanism.kind", f"expected one of {', '.join(_RIGS)}, got {mechanism.kind!r}"
        ) from None
    rig: Rig = make(mechanism)
    return rig
