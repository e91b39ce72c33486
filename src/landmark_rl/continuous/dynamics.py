"""Gymnasium's classic-control dynamics compiled (numba, float64): CartPole-v1, MountainCar-v0,
Acrobot-v1.

Each ``*_step`` is Gymnasium 1.x's ``step()`` written out operation by operation in the same
order (no fused multiply-add, no fast-math), on a float64 state array updated in place; the
observation is the float32 array Gymnasium returns, cast back to float64. tests/test_continuous_
dynamics.py replays ≥ 10 000 steps per environment against Gymnasium's own ``step()``.

Start states (:func:`reset_state`) are drawn from the run's ``np.random.Generator`` with
``low + (high - low) * rng.random()`` per component, the formula of numpy's
``Generator.uniform``; Gymnasium's ``reset(seed=s)`` draws from ``np.random.default_rng(s)`` the
same way, so a kernel given ``default_rng(s)`` starts where ``reset(seed=s)`` does (tested). In a
learning run the draws come from the agent's stream (spawned from the run's SeedSequence),
interleaved with its ε-greedy draws: a different stream from any ``reset(seed)``, equally
reproducible.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math

import llvmlite.binding
import llvmlite.ir
import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

#: Compiled environments by Gymnasium id → kind code used by the kernels.
CARTPOLE, MOUNTAINCAR, ACROBOT = 0, 1, 2
COMPILED_ENVS = {"CartPole-v1": CARTPOLE, "MountainCar-v0": MOUNTAINCAR, "Acrobot-v1": ACROBOT}
#: Internal state size, observation size, actions and TimeLimit of each kind.
STATE_SIZE = (4, 2, 4)
OBS_SIZE = (4, 2, 6)
N_ACTIONS = (2, 3, 3)
TIME_LIMIT = (500, 200, 500)

# CartPole-v1 (gymnasium/envs/classic_control/cartpole.py)
_CP_GRAVITY = 9.8
_CP_MASSCART = 1.0
_CP_MASSPOLE = 0.1
_CP_TOTAL_MASS = _CP_MASSPOLE + _CP_MASSCART
_CP_LENGTH = 0.5
_CP_POLEMASS_LENGTH = _CP_MASSPOLE * _CP_LENGTH
_CP_FORCE_MAG = 10.0
_CP_TAU = 0.02
_CP_THETA_THRESHOLD = 12 * 2 * math.pi / 360
_CP_X_THRESHOLD = 2.4

# MountainCar-v0
_MC_MIN_POSITION = -1.2
_MC_MAX_POSITION = 0.6
_MC_MAX_SPEED = 0.07
_MC_GOAL_POSITION = 0.5
_MC_GOAL_VELOCITY = 0
_MC_FORCE = 0.001
_MC_GRAVITY = 0.0025

# Acrobot-v1 ("book" dynamics, no torque noise)
_AC_L1 = 1.0
_AC_M1 = 1.0
_AC_M2 = 1.0
_AC_LC1 = 0.5
_AC_LC2 = 0.5
_AC_MOI = 1.0
_AC_MAX_VEL_1 = 4 * math.pi
_AC_MAX_VEL_2 = 9 * math.pi
_AC_DT = 0.2
_PI = math.pi


#: The C library's ``pow`` under a name LLVM does not know as a builtin (glibc's alias
#: ``powf64``), so ``pow(x, 2.0)`` is not rewritten to ``x * x``: Gymnasium's Acrobot squares
#: numpy float64 scalars with ``**``, which calls ``pow``, and glibc's ``pow`` differs from
#: ``x * x`` in the last bit for about 1 value in 1000. Where the alias is missing (not glibc),
#: ``pow``: then the replay agrees to float tolerance instead of bit for bit.
def _pow_symbol() -> str:
    libm = ctypes.util.find_library("m")
    if libm is None or not hasattr(ctypes.CDLL(libm), "powf64"):
        return "pow"
    llvmlite.binding.load_library_permanently(libm)  # the JIT resolves the alias from here
    return "powf64"


POW_SYMBOL = _pow_symbol()


@intrinsic
def _libm_pow(typingctx, x, y):  # pragma: no cover - compiled
    sig = types.float64(types.float64, types.float64)

    def codegen(context, builder, signature, args):
        double = llvmlite.ir.DoubleType()
        fnty = llvmlite.ir.FunctionType(double, [double, double])
        return builder.call(cgutils.get_or_insert_function(builder.module, fnty, POW_SYMBOL), args)

    return sig, codegen


@njit(cache=True, inline="always")
def _sq(x):  # pragma: no cover - compiled
    """``x ** 2`` of a numpy float64 scalar: the C library's ``pow(x, 2.0)``."""
    return _libm_pow(x, 2.0)


@njit(cache=True, inline="always")
def _f32(x):  # pragma: no cover - compiled
    """x rounded to float32 and back: the value of Gymnasium's float32 observation."""
    return np.float64(np.float32(x))


@njit(cache=True)
def cartpole_step(state, action, obs):  # pragma: no cover - compiled
    """CartPole-v1 ``step`` (Euler integrator): returns (reward, terminated)."""
    x = state[0]
    x_dot = state[1]
    theta = state[2]
    theta_dot = state[3]
    force = _CP_FORCE_MAG if action == 1 else -_CP_FORCE_MAG
    costheta = math.cos(theta)
    sintheta = math.sin(theta)
    temp = (force + _CP_POLEMASS_LENGTH * (theta_dot * theta_dot) * sintheta) / _CP_TOTAL_MASS
    thetaacc = (_CP_GRAVITY * sintheta - costheta * temp) / (
        _CP_LENGTH * (4.0 / 3.0 - _CP_MASSPOLE * (costheta * costheta) / _CP_TOTAL_MASS)
    )
    xacc = temp - _CP_POLEMASS_LENGTH * thetaacc * costheta / _CP_TOTAL_MASS
    x = x + _CP_TAU * x_dot
    x_dot = x_dot + _CP_TAU * xacc
    theta = theta + _CP_TAU * theta_dot
    theta_dot = theta_dot + _CP_TAU * thetaacc
    state[0] = x
    state[1] = x_dot
    state[2] = theta
    state[3] = theta_dot
    for i in range(4):
        obs[i] = _f32(state[i])
    terminated = (
        x < -_CP_X_THRESHOLD
        or x > _CP_X_THRESHOLD
        or theta < -_CP_THETA_THRESHOLD
        or theta > _CP_THETA_THRESHOLD
    )
    # Gymnasium's reward is 1 on every step, the terminating one included.
    return 1.0, terminated


@njit(cache=True)
def mountaincar_step(state, action, obs):  # pragma: no cover - compiled
    """MountainCar-v0 ``step``: returns (reward, terminated)."""
    position = state[0]
    velocity = state[1]
    velocity += (action - 1) * _MC_FORCE + math.cos(3 * position) * (-_MC_GRAVITY)
    velocity = min(max(velocity, -_MC_MAX_SPEED), _MC_MAX_SPEED)
    position += velocity
    position = min(max(position, _MC_MIN_POSITION), _MC_MAX_POSITION)
    if position == _MC_MIN_POSITION and velocity < 0:
        velocity = 0.0
    state[0] = position
    state[1] = velocity
    obs[0] = _f32(position)
    obs[1] = _f32(velocity)
    return -1.0, position >= _MC_GOAL_POSITION and velocity >= _MC_GOAL_VELOCITY


@njit(cache=True, inline="always")
def _acrobot_dsdt(theta1, theta2, dtheta1, dtheta2, a):  # pragma: no cover - compiled
    """Acrobot's ``_dsdt`` ("book"): (dθ1, dθ2, ddθ1, ddθ2); the torque's derivative is 0."""
    m1 = _AC_M1
    m2 = _AC_M2
    l1 = _AC_L1
    lc1 = _AC_LC1
    lc2 = _AC_LC2
    I1 = _AC_MOI
    I2 = _AC_MOI
    g = 9.8
    d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * math.cos(theta2)) + I1 + I2
    d2 = m2 * (lc2**2 + l1 * lc2 * math.cos(theta2)) + I2
    phi2 = m2 * lc2 * g * math.cos(theta1 + theta2 - _PI / 2.0)
    phi1 = (
        -m2 * l1 * lc2 * _sq(dtheta2) * math.sin(theta2)
        - 2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * math.sin(theta2)
        + (m1 * lc1 + m2 * l1) * g * math.cos(theta1 - _PI / 2)
        + phi2
    )
    ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * _sq(dtheta1) * math.sin(theta2) - phi2) / (
        m2 * lc2**2 + I2 - _sq(d2) / d1
    )
    ddtheta1 = -(d2 * ddtheta2 + phi1) / d1
    return dtheta1, dtheta2, ddtheta1, ddtheta2


@njit(cache=True, inline="always")
def _wrap(x, m, M):  # pragma: no cover - compiled
    diff = M - m
    while x > M:
        x = x - diff
    while x < m:
        x = x + diff
    return x


@njit(cache=True, inline="always")
def _bound(x, m, M):  # pragma: no cover - compiled
    return min(max(x, m), M)


@njit(cache=True)
def acrobot_step(state, action, obs):  # pragma: no cover - compiled
    """Acrobot-v1 ``step``: one RK4 step of ``dt = 0.2`` as Gymnasium's ``rk4`` makes it
    (``y0 + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)``), angles wrapped, velocities bounded.

    Returns (reward, terminated)."""
    torque = -1.0 if action == 0 else (0.0 if action == 1 else 1.0)
    dt = _AC_DT - 0.0  # rk4's ``t[i + 1] - t[i]``
    dt2 = dt / 2.0
    y0, y1, y2, y3 = state[0], state[1], state[2], state[3]
    a1, b1, c1, e1 = _acrobot_dsdt(y0, y1, y2, y3, torque)
    a2, b2, c2, e2 = _acrobot_dsdt(
        y0 + dt2 * a1, y1 + dt2 * b1, y2 + dt2 * c1, y3 + dt2 * e1, torque + dt2 * 0.0
    )
    a3, b3, c3, e3 = _acrobot_dsdt(
        y0 + dt2 * a2, y1 + dt2 * b2, y2 + dt2 * c2, y3 + dt2 * e2, torque + dt2 * 0.0
    )
    a4, b4, c4, e4 = _acrobot_dsdt(
        y0 + dt * a3, y1 + dt * b3, y2 + dt * c3, y3 + dt * e3, torque + dt * 0.0
    )
    w = dt / 6.0
    n0 = y0 + w * (a1 + 2 * a2 + 2 * a3 + a4)
    n1 = y1 + w * (b1 + 2 * b2 + 2 * b3 + b4)
    n2 = y2 + w * (c1 + 2 * c2 + 2 * c3 + c4)
    n3 = y3 + w * (e1 + 2 * e2 + 2 * e3 + e4)
    n0 = _wrap(n0, -_PI, _PI)
    n1 = _wrap(n1, -_PI, _PI)
    n2 = _bound(n2, -_AC_MAX_VEL_1, _AC_MAX_VEL_1)
    n3 = _bound(n3, -_AC_MAX_VEL_2, _AC_MAX_VEL_2)
    state[0] = n0
    state[1] = n1
    state[2] = n2
    state[3] = n3
    acrobot_observation(state, obs)
    terminated = -math.cos(n0) - math.cos(n1 + n0) > 1.0
    return (0.0 if terminated else -1.0), terminated


@njit(cache=True)
def acrobot_observation(state, obs):  # pragma: no cover - compiled
    """Acrobot's ``_get_ob``: (cos θ1, sin θ1, cos θ2, sin θ2, dθ1, dθ2) as float32."""
    obs[0] = _f32(math.cos(state[0]))
    obs[1] = _f32(math.sin(state[0]))
    obs[2] = _f32(math.cos(state[1]))
    obs[3] = _f32(math.sin(state[1]))
    obs[4] = _f32(state[2])
    obs[5] = _f32(state[3])


@njit(cache=True)
def step(kind, state, action, obs):  # pragma: no cover - compiled
    """One step of environment ``kind``: (reward, terminated); ``state`` and ``obs`` in place."""
    if kind == CARTPOLE:
        return cartpole_step(state, action, obs)
    if kind == MOUNTAINCAR:
        return mountaincar_step(state, action, obs)
    return acrobot_step(state, action, obs)


@njit(cache=True)
def reset_state(kind, rng, state, obs):  # pragma: no cover - compiled
    """Draw a start state as Gymnasium's ``reset`` does (see the module docstring)."""
    if kind == CARTPOLE:
        for i in range(4):
            state[i] = -0.05 + (0.05 - -0.05) * rng.random()
            obs[i] = _f32(state[i])
    elif kind == MOUNTAINCAR:
        state[0] = -0.6 + (-0.4 - -0.6) * rng.random()
        state[1] = 0.0
        obs[0] = _f32(state[0])
        obs[1] = 0.0
    else:
        # Acrobot keeps its start state as float32.
        for i in range(4):
            state[i] = _f32(-0.1 + (0.1 - -0.1) * rng.random())
        acrobot_observation(state, obs)


def set_state(kind: int, state: np.ndarray, env_state: object) -> np.ndarray:
    """``state`` filled from a Gymnasium env's ``unwrapped.state`` (for replay tests)."""
    values = np.asarray(env_state, dtype=np.float64).reshape(-1)
    state[: STATE_SIZE[kind]] = values[: STATE_SIZE[kind]]
    return state
