"""The model layer: what a mechanism is.

DH tables, the serial chain's kinematics, transforms, the closed chains' geometry, model
files and the catalog of built-in models, and the :class:`~kinsim.model.mechanism.Mechanism`
protocol every kind implements. Imports nothing above itself.

Modules:

- ``mechanism``: the protocol of everything kinsim moves (task, solutions, commands, output)
- ``dh``: Denavit-Hartenberg rows and tables, both conventions
- ``dh_text``: a DH table as a reader sees it (plain text, HTML for Jupyter)
- ``chain``: a serial chain: forward kinematics, every DH frame, the geometric Jacobian
- ``transforms``: homogeneous transforms, rotations, quaternions (``wxyz``), pose errors
- ``trig``: fast, accurate cos and sin of float64 arrays
- ``fkprogram``: kinematics traced once into a straight-line program for a compiled kernel
- ``fastfk``: compiled forward kinematics: the program replayed over a batch by numba
- ``fk_kernels``: the serial chain's numba kernels (imported only by ``fastfk``)
- ``pose_kernels``: compiled pose errors for the batches a run measures
- ``acceleration``: acceleration kinematics of a serial chain from ``q, qd, qdd``
- ``accel_kernels``: its compiled kernels (imported lazily by ``acceleration``)
- ``jit``: when the numba kernels compile (announced once, timed), or that they do not
- ``dynamics``: the mass of a link: mass, centre of mass, inertia, in one DH frame
- ``planar``: planar two-link geometry the closed chains share (the lecture's IK steps)
- ``linkage``: the closed chains' common half of the Mechanism protocol
- ``fivebar``: the lecture's five-bar linkage, solved in the lecture's steps
- ``quadruped``: the lecture's planar quadruped "doggy", solved in the lecture's steps
- ``from_axes``: a DH table from joint-axis lines (what a URDF or MJCF says)
- ``fields``: typed fields out of parsed TOML, with errors naming file and field
- ``modelfile``: model files (``models/<name>/<name>.toml``) validated into SI-unit models
- ``model_text``: a serial model file's text from a DH table (what ``kinsim import`` writes)
- ``catalog``: where models are found: built in, ``./models/``, ``$KINSIM_MODELS``
- ``bounds``: the documented, physically sensible range of every input
- ``memory``: how much memory the machine has free, for plans of large allocations
"""
