"""Workspace maps: where a mechanism reaches, with how many IK branches and how dexterously.

Between IK and physics (it uses the model and IK only, no MuJoCo). Each mechanism kind's
workspace side is its mapper (:func:`~kinsim.workspace.kinds.mapper_for`).

Modules:

- ``build``: :func:`~kinsim.workspace.build.workspace_map`: every argument checked, then the mapper
- ``kinds``: the mapper of each mechanism kind (its map, orientations, options, skeleton)
- ``serial``: serial arms by joint-space sampling and batched FK, streamed in chunks
- ``branches``: each sample's closed-form IK branch from its joint values
- ``linkage``: closed chains (five-bar, quadruped) by their IK at every voxel centre
- ``oriented``: a serial arm's orientation-aware (dexterous) map by IK at voxel centres
- ``grid``: the voxel grid, an axis-aligned box of cubic voxels
- ``map``: the map, its envelope and its summary
- ``section``: a cross-section through any plane
- ``distance``: the signed distance of points from the map's envelope
- ``crossing``: where a path crosses the envelope
- ``view``: the finished arrays a workspace picture shows
- ``stored``: the default maps kept on disk between processes (the user cache folder)
"""
