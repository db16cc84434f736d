"""Kinematic calibration: the DH table a robot really has, from measured tool poses.

Importing this package loads no MuJoCo; :mod:`~kinsim.calibration.plan` and
:mod:`~kinsim.calibration.simulate` do.

Modules, one concept each:

- ``parameters``: what is identified (every DH parameter, base, tool, Hayati's ``beta``)
- ``kinematics``: tool poses and the analytic identification Jacobian of those parameters
- ``identifiability``: which of them the measurements tell apart (rank-revealing QR)
- ``measurements``: joint readings and measured poses, and their CSV file
- ``identify``: Levenberg-Marquardt over the identifiable parameters, :func:`calibrate`
- ``result``: the :class:`Calibration` it returns (parameters, deviations, residuals)
- ``report``: a calibration's report as text lines (mm and deg)
- ``plan``: the configurations worth measuring, kept clear of collisions (MuJoCo)
- ``simulate``: a true robot with random errors, measured in MuJoCo: the proof
"""

from kinsim.calibration.identify import calibrate
from kinsim.calibration.measurements import Measurements, read_measurements
from kinsim.calibration.result import Calibration, Estimate, Residuals

__all__ = ["Calibration", "Estimate", "Measurements", "Residuals", "calibrate", "read_measurements"]
