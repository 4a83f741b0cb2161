"""Experiments: the study's protocols, the Parquet results store and the runners.

* :mod:`selfright.experiments.protocols`: grids, configurations and per-trial seeds;
* :mod:`selfright.experiments.store`: the resumable Parquet store and its summaries;
* :mod:`selfright.experiments.runners`: the local (threaded) and Dask runners.
"""
