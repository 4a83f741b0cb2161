"""A plain reference version of the batched rollout (docs/simulation.md): one ``mj_step`` loop.

:func:`selfright.sim.rollout.run_trials` steps through MuJoCo's native ``mujoco.rollout``; this
loop shares no code with it and must give the same states, bit for bit (mujoco's own tests check
its C rollout against a Python ``py_rollout`` in the same way).
"""

from __future__ import annotations

import mujoco
import numpy as np

FULLPHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)


def python_rollout(
    model: mujoco.MjModel, data: mujoco.MjData, state0: np.ndarray, control: np.ndarray
) -> np.ndarray:
    """The same open-loop rollout as ``mujoco.rollout`` with a plain ``mj_step`` loop.

    Each run starts from ``state0`` with a zero solver warm start, as a rollout segment does.

    Parameters
    ----------
    model : mujoco.MjModel
    data : mujoco.MjData
        Scratch data of ``model`` (overwritten).
    state0 : ndarray, shape (nstate,)
        Full-physics state to start from.
    control : ndarray, shape (nstep, nu)
        Controls of each step.

    Returns
    -------
    ndarray, shape (nstep, nstate)
        The state after each step.
    """
    mujoco.mj_resetData(model, data)
    mujoco.mj_setState(model, data, state0, FULLPHYSICS)
    data.qacc_warmstart[:] = 0.0
    out = np.empty((control.shape[0], state0.size))
    for k in range(control.shape[0]):
        data.ctrl[:] = control[k]
        mujoco.mj_step(model, data)
        mujoco.mj_getState(model, data, out[k], FULLPHYSICS)
    return out
