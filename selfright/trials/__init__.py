"""Trials: how a trial varies, and the analysis of one body-pose series, simulated or tracked.

* :mod:`selfright.trials.spec`: a robot's trial-to-trial variation and one trial's draw of it;
* :mod:`selfright.trials.analysis`: outcome, times, heading change and energy of a trial;
* :mod:`selfright.trials.righting_path`: the path a trial takes: its rotation axis (the study's
  beta/2), righting mode (pitch or roll) and first body contact (docs/trials.md);
* :mod:`selfright.trials.rotations`: the analysis' rotation arithmetic on plain arrays, by the
  compiled kernels behind scipy's ``Rotation`` (its numbers, bit for bit);
* :mod:`selfright.trials.tracking`: DLTdv marker files, rigid (Kabsch) fits and virtual markers;
* :mod:`selfright.trials.body_frames`: midline and 3-point body frames for animals;
* :mod:`selfright.trials.dlt`: DLT triangulation of pixel tracks from two or more cameras;
* :mod:`selfright.trials.pixel_tracks`: DeepLabCut and DLTdv pixel-track readers;
* :mod:`selfright.trials.orientation_series`: IMU quaternion series and their mounting
  (docs/tracking.md).
"""
