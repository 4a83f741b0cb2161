"""Experiments: the study's protocols, the Parquet results store, the runners and design maps.

* :mod:`selfright.experiments.protocols`: grids, configurations and per-trial seeds;
* :mod:`selfright.experiments.store`: the resumable Parquet store of a sweep's trials;
* :mod:`selfright.experiments.summary`: a sweep's per-cell summaries, read without the store;
* :mod:`selfright.experiments.runners`: the local (threaded) and Dask runners;
* :mod:`selfright.experiments.design`: design maps of one measure over one or two morphology
  fields (docs/design.md);
* :mod:`selfright.experiments.schedule_sweep`: sweeps over one or two parameters of a motion
  schedule, of any robot (docs/experiments.md);
* :mod:`selfright.experiments.terrain_sweep`: the symmetric protocol on every slope x
  downhill direction, one resumable sweep per ground (docs/terrain.md);
* :mod:`selfright.experiments.assembly_design`: design maps of an assembly's P_right over its
  friction and schedule parameters (docs/design.md);
* :mod:`selfright.experiments.attempt_table`: attempt trials as one row per attempt;
* :mod:`selfright.experiments.leg_robot`: the leg-assisted winged robot's barriers and
  protocol (docs/leg-robot.md);
* :mod:`selfright.experiments.opening_energy`: each trial's kinetic energy at the end of
  opening against its landscape's barriers, with the path measures (docs/trials.md).
"""
