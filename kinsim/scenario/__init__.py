"""The scenario layer: what a run is, and running it.

The validated scenario (:mod:`~kinsim.scenario.spec`), its file loader, one parser per
table (:mod:`~kinsim.scenario.load`, :mod:`~kinsim.scenario.tables`), trajectories
(:mod:`~kinsim.scenario.trajectory`), planning and path following
(:mod:`~kinsim.scenario.plan`, :mod:`~kinsim.scenario.follow`), the world and motor
checks (:mod:`~kinsim.scenario.physical`), the verdict (:mod:`~kinsim.scenario.verdict`:
one rule names it, :func:`~kinsim.scenario.verdict.decide`), the result
(:mod:`~kinsim.scenario.result`) and the run itself (:mod:`~kinsim.scenario.run`).
Imports only from the layers below it.
"""
