"""The physics layer: MuJoCo models of every mechanism, one simulation harness, checks.

Imports only from the layers below it; :mod:`~kinsim.physics.settings` loads no MuJoCo.
Each mechanism kind's MuJoCo side is its rig (:func:`~kinsim.physics.rigs.rig_for`).

Modules:

- ``engine``: the one place kinsim imports MuJoCo and dm_control
- ``settings``: physics settings and obstacles, validated once, in SI units (no MuJoCo)
- ``xml``: MJCF text: full-precision floats, scene files, servo gains
- ``serial_model``: a serial arm's MJCF from its DH table
- ``serial_dress``: what a serial arm stands on and holds (pedestal, flange, tool), drawn
- ``linkage_model``: the five-bar's and the quadruped's MJCF
- ``scene``: ``models/<name>/scene.xml``: the model at home, framed and lit
- ``rig``: the :class:`Rig` protocol: what the physics layer needs of a mechanism kind
- ``rigs``: the rig of each mechanism kind, by its ``kind``
- ``rig_serial``: a serial arm's rig: model, readouts, consistency, ``kinsim check``
- ``rig_linkage``: what the closed chains' rigs share: settings, files, loop gaps, check runs
- ``rig_fivebar``: the five-bar's rig
- ``rig_quadruped``: the quadruped's rig
- ``harness``: one simulation harness for every mechanism: servos, motors, torque, stepping
- ``stored``: the generated models' text, kept on disk between processes
- ``rollout``: many simulations at once through ``mujoco.batch``, in chunks
- ``stability``: whether the servos will be stable, from the compiled model
- ``world``: clearance from the floor, pedestal, obstacles and the robot's own links
- ``geoms``: a compiled model's primitive geometry, as plain records for the recorder
- ``check``: ``kinsim check``: a mechanism's MuJoCo model against its analytic model
- ``build``: the committed model files, regenerated or checked (``kinsim build --check``)
- ``description``: a URDF or MJCF as MuJoCo loads it: its serial chains and their FK
- ``certificate``: FK of a DH table against MuJoCo's FK of a robot description
- ``importer``: ``kinsim import``: a URDF or MJCF serial chain as a kinsim model
- ``urdf_export``: ``kinsim export --urdf``: a kinsim model as a URDF, proven by MuJoCo
"""
