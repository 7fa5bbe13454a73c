"""Perception: the head camera's depth image to typed, named landmarks and the state.

Plain functions (numpy/scipy, no Drake) in ``geometry`` (pixels to world points, the
table plane), ``segmentation`` (clusters, stacks, oriented rectangles), ``naming``
(stable names) and ``predicates`` (on, clear, flat, thin, stackable);
``pipeline.Perception`` runs them on a frame, typing boxes by the world knowledge
(``iropro_drake.knowledge``). ``system.PerceptionSystem`` wraps it as a Drake
LeafSystem; ``synthetic`` ray-casts test frames. Rendering the station's scenes is
``iropro_drake.camera``, the layer above both.
"""
