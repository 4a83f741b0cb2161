"""Trials: the analysis of one body-pose series, simulated or tracked.

* :mod:`selfright.trials.analysis`: outcome, times, heading change and energy of a trial;
* :mod:`selfright.trials.tracking`: marker files, rigid fits and virtual markers.
"""
