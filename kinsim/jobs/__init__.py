"""The jobs layer: runs as a user starts them, each simulated and recorded.

:func:`~kinsim.jobs.run.run_scenario` simulates a scenario (:mod:`kinsim.scenario.run`)
and writes its recording (:mod:`kinsim.recording`). Imports only from the layers below.

Modules:

- ``run``: one scenario run, simulated and recorded; its baseline compared or rewritten
- ``preflight``: what a batch of runs can be checked for before the first physics step
- ``pool``: kinsim's pool of worker processes, and how its workers live and die
- ``quick_exit``: kinsim's processes end without the interpreter's teardown
- ``parallel``: many runs on every core, scenarios run whole on the pool
- ``sweep_file``: sweep files: one base scenario and the parameters that vary it
- ``models``: model files and compiled models shared by the runs of a batch
- ``sweep``: ``kinsim sweep``: every variant of a sweep file run, one row each, resumable
- ``workspace``: a workspace map as a user asks for it, and a run's workspace overlay
- ``calibrate``: calibration jobs: the proof by simulation
- ``grade``: ``kinsim grade fk|ik``: a user's function against kinsim's FK and MuJoCo
- ``grade_cases``: the configurations and targets ``kinsim grade`` puts to the function
- ``grade_report``: what ``kinsim grade`` reports, as text and as JSON
"""
