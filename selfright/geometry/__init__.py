"""Geometry: the morphology, the one sampling of its shape, and every orientation convention.

* :mod:`selfright.geometry.morphology`: the frozen :class:`Morphology`, its validation and files;
* :mod:`selfright.geometry.shape`: body and wing shells, poses, thin-shell mass properties;
* :mod:`selfright.geometry.orientation`: frames, angle conventions and the conversions;
* :mod:`selfright.geometry.ground`: the ground: slope, friction, compliance, roughness
  (docs/terrain.md);
* :mod:`selfright.geometry.assembly`: robots assembled from mesh parts (TOML files, units, body
  frame, joints, mass properties; docs/assembly.md);
* :mod:`selfright.geometry.decompose`: convex decomposition of a part's mesh (CoACD), cached by
  mesh hash (docs/robots.md).
"""
