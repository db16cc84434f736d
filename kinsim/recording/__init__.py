"""The recording layer: Rerun recordings of runs, read back, and regression baselines.

It receives finished runs from the scenario layer and holds no computation of its own.

Modules:

- ``entities``: the layout of a recording: entity paths, the timeline, quaternion order
- ``series``: the parts of a run recording, each logged as columns
- ``write``: a run's recording, written columnar and atomically
- ``stream``: a run recorded as it streams, piece by piece (:class:`RecordingSink`)
- ``window_max``: an error series decimated to the largest value of each interval
- ``files``: files written atomically; what a killed process left is swept
- ``read``: recordings read back to arrays, for tests and baselines
- ``baseline``: a fresh run compared with its baseline; the samples a baseline keeps
- ``layout``: what a person sees: the viewer layout (blueprint), camera, series styles
- ``shapes``: how a recording draws MuJoCo geoms, paths and a mechanism's joints
- ``verdict_view``: how a run's verdict is shown: headline word, colour, reasons, figures
- ``colors``: the colours of workspace pictures (Rerun and PNG alike)
- ``workspace``: workspace maps as Rerun recordings, and a run's workspace overlay
- ``figure``: a workspace cross-section as a PNG
- ``sweep``: the recording of a sweep: its figures against its parameters
- ``calibration``: a calibration's recording: residuals before and after, the report
- ``screenshot``: screenshots of the Rerun viewer without a display
"""
