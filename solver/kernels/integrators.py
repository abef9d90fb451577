"""Time integrators: velocity Verlet and the 5th-order (six-value) Gear predictor-corrector.

Both act on the three degrees of freedom (x, y, theta) of every particle and need one force
evaluation per step. Each is split into a predictor (positions to t + dt, velocities at which
the forces are evaluated) and a corrector (new velocities from the new forces). The loops run
over the flattened [n * 3] degrees of freedom, which lets the compiler vectorise them.
"""

import numpy as np
from numba import njit

# Gear corrector coefficients for second-order equations, six values (r0..r5).
# Allen & Tildesley, Computer Simulation of Liquids (1987), appendix E: alpha0 = 3/16 for
# forces that depend on positions only; Gear, Numerical Initial Value Problems in Ordinary
# Differential Equations (1971): alpha0 = 3/20 when the forces depend on velocity.
GEAR_ALPHA = np.array([3.0 / 16.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0])


# Values below this are set to zero: a particle at rest lets the Gear derivatives and the
# damped velocities decay geometrically into the subnormal range, where every operation on
# them costs a hundred times more (measured: a Gear step slowed tenfold within 20 000 steps).
TINY = 1.0e-250


@njit(cache=True, inline="always", error_model="numpy")
def _flush(value):
    return value if abs(value) > TINY else 0.0


@njit(cache=True, error_model="numpy")
def verlet_predict(position, velocity, acceleration, eval_velocity, time_step):
    """Drift and half kick of velocity Verlet; arrays [n, 3] updated in place.

    ``velocity`` holds v(t + dt/2) afterwards, so that dt * velocity is the exact position
    change of the step; ``eval_velocity`` holds v(t) + a(t) dt, a second-order estimate of
    v(t + dt) at which the damping forces are evaluated (evaluating them at the half-step
    velocity would make the scheme first order).
    """
    p = position.reshape(-1)
    v = velocity.reshape(-1)
    a = acceleration.reshape(-1)
    e = eval_velocity.reshape(-1)
    half = 0.5 * time_step
    for k in range(p.shape[0]):
        kick = half * a[k]
        v_half = v[k] + kick
        p[k] += time_step * v_half
        v[k] = v_half
        e[k] = v_half + kick


@njit(cache=True, error_model="numpy")
def verlet_correct(velocity, acceleration, force, inverse_mass, time_step):
    """Second half kick: a(t + dt) = F / m, v(t + dt) = v(t + dt/2) + a dt / 2.

    ``inverse_mass`` [n, 3] holds 1/m, 1/m, 1/I. A non-finite velocity shows up in the next
    predicted positions, where the time loop's drift check catches it.
    """
    v = velocity.reshape(-1)
    a = acceleration.reshape(-1)
    f = force.reshape(-1)
    w = inverse_mass.reshape(-1)
    half = 0.5 * time_step
    for k in range(v.shape[0]):
        accel = _flush(f[k] * w[k])
        a[k] = accel
        v[k] = _flush(v[k] + half * accel)


@njit(cache=True, error_model="numpy")
def gear_predict(gear, position, eval_velocity, step_velocity, time_step):
    """Gear predictor: Taylor (Pascal-triangle) extrapolation of the six scaled derivatives.

    ``gear`` [6, n, 3] holds r_k = dt^k x^(k) / k!. Afterwards ``position`` = r0 and
    ``eval_velocity`` = r1 / dt (predicted); ``step_velocity`` = (new r0 - old r0) / dt, the
    mean velocity over the step that increments the tangential springs.
    """
    g = gear.reshape(6, -1)
    p = position.reshape(-1)
    e = eval_velocity.reshape(-1)
    s = step_velocity.reshape(-1)
    inv_dt = 1.0 / time_step
    for k in range(g.shape[1]):
        r1 = g[1, k]
        r2 = g[2, k]
        r3 = g[3, k]
        r4 = g[4, k]
        r5 = g[5, k]
        change = r1 + r2 + r3 + r4 + r5
        new_r1 = r1 + 2.0 * r2 + 3.0 * r3 + 4.0 * r4 + 5.0 * r5
        g[0, k] += change
        g[1, k] = new_r1
        g[2, k] = r2 + 3.0 * r3 + 6.0 * r4 + 10.0 * r5
        g[3, k] = r3 + 4.0 * r4 + 10.0 * r5
        g[4, k] = r4 + 5.0 * r5
        p[k] = g[0, k]
        e[k] = new_r1 * inv_dt
        s[k] = change * inv_dt


@njit(cache=True, error_model="numpy")
def gear_correct(gear, position, velocity, force, inverse_mass, time_step, alpha0):
    """Gear corrector: r_k += alpha_k (dt^2/2 a - r2_predicted), alpha0 given (3/16 or 3/20).

    Updates ``position`` and ``velocity`` from the corrected r0, r1. A non-finite value shows
    up in the next predicted positions, where the time loop's drift check catches it.
    """
    g = gear.reshape(6, -1)
    p = position.reshape(-1)
    v = velocity.reshape(-1)
    f = force.reshape(-1)
    w = inverse_mass.reshape(-1)
    half_dt2 = 0.5 * time_step * time_step
    inv_dt = 1.0 / time_step
    a1 = GEAR_ALPHA[1]
    a3 = GEAR_ALPHA[3]
    a4 = GEAR_ALPHA[4]
    a5 = GEAR_ALPHA[5]
    for k in range(g.shape[1]):
        delta = half_dt2 * f[k] * w[k] - g[2, k]
        g[0, k] += alpha0 * delta
        g[1, k] = _flush(g[1, k] + a1 * delta)
        g[2, k] = _flush(g[2, k] + delta)
        g[3, k] = _flush(g[3, k] + a3 * delta)
        g[4, k] = _flush(g[4, k] + a4 * delta)
        g[5, k] = _flush(g[5, k] + a5 * delta)
        p[k] = g[0, k]
        v[k] = g[1, k] * inv_dt
