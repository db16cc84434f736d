"""The model layer: what a mechanism is.

DH rows and tables (:mod:`~kinsim.model.dh`), the serial chain's forward kinematics and
Jacobian (:mod:`~kinsim.model.chain`), transforms (:mod:`~kinsim.model.transforms`), the
closed chains' geometry (:mod:`~kinsim.model.fivebar`, :mod:`~kinsim.model.quadruped`),
model files and the catalog of built-in models (:mod:`~kinsim.model.modelfile`,
:mod:`~kinsim.model.catalog`), and the :class:`~kinsim.model.mechanism.Mechanism`
protocol every kind implements. Imports nothing above itself.
"""
