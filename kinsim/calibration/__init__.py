"""Kinematic calibration: the DH table a robot really has, from measured tool poses.

The concepts, one module each:

* :mod:`~kinsim.calibration.parameters`: what is identified (every DH parameter, the
  base and the tool, Hayati's ``beta`` for nearly parallel axes) and its names;
* :mod:`~kinsim.calibration.kinematics`: tool poses and the analytic identification
  Jacobian as functions of those parameters;
* :mod:`~kinsim.calibration.identifiability`: which of them the measurements can tell
  apart (rank-revealing QR), condition number, observability index;
* :mod:`~kinsim.calibration.measurements`: joint readings and measured poses, their CSV;
* :mod:`~kinsim.calibration.identify`: Levenberg-Marquardt, :func:`calibrate`;
* :mod:`~kinsim.calibration.result`: the :class:`Calibration` it returns;
* :mod:`~kinsim.calibration.report`: its report as text lines;
* :mod:`~kinsim.calibration.plan`: the configurations worth measuring (MuJoCo's world
  checks keep them clear of collisions);
* :mod:`~kinsim.calibration.simulate`: a true robot with random errors, measured in MuJoCo.

Importing this package loads no MuJoCo; :mod:`plan` and :mod:`simulate` do.
"""

from kinsim.calibration.identify import calibrate
from kinsim.calibration.measurements import Measurements, read_measurements
from kinsim.calibration.result import Calibration, Estimate, Residuals

__all__ = ["Calibration", "Estimate", "Measurements", "Residuals", "calibrate", "read_measurements"]
