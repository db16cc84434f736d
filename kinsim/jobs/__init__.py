"""The jobs layer: runs as a user starts them, each simulated and recorded.

:func:`~kinsim.jobs.run.run_scenario` simulates a scenario (:mod:`kinsim.scenario.run`)
and writes its recording (:mod:`kinsim.recording`). Imports only from the layers below.
"""
