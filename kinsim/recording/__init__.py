"""The recording layer: Rerun recordings of runs, read back, and regression baselines.

The layout (:mod:`~kinsim.recording.entities`), writing (:mod:`~kinsim.recording.write`),
reading back (:mod:`~kinsim.recording.read`) and baselines
(:mod:`~kinsim.recording.baseline`). It receives finished runs from the scenario layer
and holds no computation of its own.
"""
