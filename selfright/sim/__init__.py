"""The 3D dynamic simulation of the winged robot in MuJoCo (docs: simulation.md).

* :mod:`selfright.sim.model`: the morphology as a MuJoCo model (``MjSpec``), with sensors by name;
* :mod:`selfright.sim.rollout`: settled trials, variation, batched rollout, health checks;
* :mod:`selfright.sim.render`: offscreen PNG frames and MP4 videos, with GL backend selection;
* :mod:`selfright.sim.markers`: virtual motion capture, the files ``selfright analyze`` reads;
* :mod:`selfright.sim.slow_opening`: very slow openings against the planar analysis.
"""
