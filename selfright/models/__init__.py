"""The reduced-order models, pure functions of a morphology.

* :mod:`selfright.models.planar`: planar quasi-static analysis (the study's Sec. 4, Figs. 8-9),
  computed by :mod:`selfright.models.planar_grid`, :mod:`selfright.models.section_outline`,
  :mod:`selfright.models.convex_hull` and :mod:`selfright.models.stable_states`, and mapped over
  eps and mu by :mod:`selfright.models.morphology_map` (Fig. 9); on a slope by
  :mod:`selfright.models.planar_slope`;
* :mod:`selfright.models.falling`: the falling pendulum and the opening power (Fig. 7);
* :mod:`selfright.models.landscape`: pitch-roll potential-energy landscapes and barriers, and
  the ellipsoid heading model (Fig. 11); :mod:`selfright.models.landscape_refine` refines the
  barrier at fine resolution, :mod:`selfright.models.ray_barrier` casts rays in the research
  group's convention, and :mod:`selfright.models.landscape_scan` scans an assembly's joint
  variables (:mod:`selfright.models.landscape_sweep` keeps its previous names for one release),
  :mod:`selfright.models.landscape_slope` follows the rolling contact on a slope and
  :mod:`selfright.models.height_field_rest` finds the resting pose on rough ground;
* :mod:`selfright.models.opening`: the trapezoidal wing-opening command.
"""
