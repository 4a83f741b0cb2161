"""The 3D dynamic simulation in MuJoCo (docs/simulation.md, docs/robots.md,
docs/schedules.md).

* :mod:`selfright.sim.robot`: the one robot description that every model is built from;
* :mod:`selfright.sim.robot_assembly`: robots from assembly files, and presets written as them;
* :mod:`selfright.sim.robot_mjcf`: robots from MJCF and URDF files, through MuJoCo's loader;
* :mod:`selfright.sim.model`: the description as a MuJoCo model (``MjSpec``), with sensors by name;
* :mod:`selfright.sim.schedule`: motion schedules (ramps, cycles, holds) of every servo variable;
* :mod:`selfright.sim.trial`: one trial's spec and result;
* :mod:`selfright.sim.rollout`: settled trials, variation, batched rollout, health checks;
* :mod:`selfright.sim.imu`: a simulated IMU with rate, latency, noise and bias (docs/attempts.md);
* :mod:`selfright.sim.attempts`: attempts until righted, a feedback controller on the IMU;
* :mod:`selfright.sim.render`: offscreen PNG frames and MP4 videos, with GL backend selection;
* :mod:`selfright.sim.render_robot`: offscreen frames of any robot's description;
* :mod:`selfright.sim.markers`: virtual motion capture, the files ``selfright analyze`` reads;
* :mod:`selfright.sim.slow_opening`: very slow openings against the planar analysis.
"""
