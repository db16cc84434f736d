"""Workspace maps: where a mechanism reaches, with how many IK branches and how dexterously.

Between IK and physics (it uses the model and IK only, no MuJoCo):

- :mod:`.build`: :func:`~.build.workspace_map`, every argument checked, the right engine;
- :mod:`.serial`: serial arms by joint-space sampling and batched FK, streamed in chunks;
- :mod:`.branches`: each sample's closed-form IK branch from its joint values;
- :mod:`.linkage`: closed chains by their IK at every voxel centre;
- :mod:`.oriented`: the orientation-aware (dexterous) map by IK at voxel centres;
- :mod:`.grid`, :mod:`.map`: the voxel grid, the map, its envelope and summary;
- :mod:`.section`: a cross-section through any plane; :mod:`.distance`: the signed distance
  from the envelope; :mod:`.crossing`: where a path crosses it; :mod:`.skeleton`: the
  mechanism at home, for pictures.
"""
