"""The scenario layer: what a run is, and running it.

A scenario file is loaded and validated once; a run plans the path, simulates it in
pieces, measures every piece and judges it by one verdict. Imports only from the layers
below it.

Modules:

- ``spec``: a validated scenario: what moves, along which path, judged how (SI units)
- ``load``: scenario files (``scenarios/*.toml``) read into validated :class:`Scenario` objects
- ``context``: what every table parser of one scenario file shares: fields, units, mechanism
- ``tables``: one parser per table of a scenario file, and the checks that span tables
- ``path_table``: the ``[path]`` table: which path, with which parameters
- ``limits_table``: the ``[limits]`` table: joint speed, acceleration and jerk limits
- ``redundancy_table``: a scenario's use of a 7-joint arm's redundancy
- ``trajectory``: paths in joint space, Cartesian space and a mechanism's plane, in time
- ``plan``: planning: path -> targets -> every solution -> one followed branch -> commands
- ``follow``: path following: one of the solver's solutions, sample after sample
- ``rates``: velocity, acceleration and jerk along a run, and the joints' published limits
- ``measure``: what a run measures: the commanded velocities, the error series
- ``physical``: could a real robot make this motion: the world and motor checks
- ``events``: markers on the timeline (branch switches, unreachable stretches)
- ``unreached``: the unreached samples of a streamed run, for the workspace-crossing report
- ``pieces``: the pieces of a streamed run and where they go (the :class:`Sink` protocol)
- ``stream``: a run as a stream: planned, simulated, measured and judged piece by piece
- ``verdict``: the verdict of a run: one set of rules for every mechanism, one :func:`judge`
- ``result``: the result of a run: its figures and verdict, and its finished arrays
- ``run``: run a scenario: path -> plan -> MuJoCo -> measure -> verdict
"""
