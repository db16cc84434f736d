"""The physics layer: MuJoCo models of every mechanism, one simulation harness, checks.

Settings and obstacles (:mod:`~kinsim.physics.settings`, no MuJoCo import), MJCF
generation (:mod:`~kinsim.physics.serial_model`, :mod:`~kinsim.physics.linkage_model`),
the rig of each mechanism kind (:mod:`~kinsim.physics.rigs`), the harness
(:mod:`~kinsim.physics.harness`: servos, motors and their torque limits, inverse
dynamics), the world around a robot (:mod:`~kinsim.physics.world`: clearance from the
floor, pedestal, obstacles and itself), ``kinsim check`` (:mod:`~kinsim.physics.check`)
and the committed model files (:mod:`~kinsim.physics.build`). Imports only from the model and IK
layers below it.
"""
