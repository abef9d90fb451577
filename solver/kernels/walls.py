"""Rigid-wall motion: fixed, prescribed inward velocity up to a displacement, force servo.

Wall k is the line x = position[k] (left, right) or y = position[k] (bottom, top) with an
inward normal. The force servo (as in PFC) sets the inward speed
v = (e + E / tau_i) / (k_n max(n_contacts, 1) tau), e = F_target - F, E = integral of e dt,
bounded by a maximum speed. The gain is a relaxation time tau [s], not a per-step fraction,
so a run does not change with the time step. The integral term (integral time tau_i; 0 turns
it off) removes the lag a purely proportional servo keeps while the specimen moves the wall
at a steady speed (a side wall during shear lags by k_n n_c tau v otherwise); it is not
integrated while the speed bound holds the wall (no wind-up).
"""

from numba import njit

from .state import BOTTOM, FIXED, FORCE, LEFT, RIGHT, TOP, VELOCITY

INWARD_SIGN = (1.0, -1.0, 1.0, -1.0)


@njit(cache=True, error_model="numpy")
def table_value(time, table_time, table_value_):
    """Piecewise-linear p(t) [N/m] of a table; held constant before and after its ends."""
    k = table_time.shape[0]
    if k == 0:
        return 0.0
    if time <= table_time[0]:
        return table_value_[0]
    for i in range(1, k):
        if time <= table_time[i]:
            span = table_time[i] - table_time[i - 1]
            if span <= 0.0:
                return table_value_[i]
            frac = (time - table_time[i - 1]) / span
            return table_value_[i - 1] + frac * (table_value_[i] - table_value_[i - 1])
    return table_value_[k - 1]


@njit(cache=True, error_model="numpy")
def loaded_length(walls, particles, membranes, wall, membrane_radius):
    """Length L [m] a wall loads: the distance between the walls (or membranes) beside it."""
    if wall == LEFT or wall == RIGHT:
        return walls.position[TOP] - walls.position[BOTTOM]
    if walls.active[LEFT] == 1 and walls.active[RIGHT] == 1:
        return walls.position[RIGHT] - walls.position[LEFT]
    if membranes.chain_first.shape[0] == 2:
        if wall == BOTTOM:
            left = particles.position[membranes.chain_first[0], 0]
            right = particles.position[membranes.chain_first[1], 0]
        else:
            left = particles.position[membranes.chain_last[0], 0]
            right = particles.position[membranes.chain_last[0 + 1], 0]
        return right - left - 2.0 * membrane_radius
    return walls.position[RIGHT] - walls.position[LEFT]


@njit(cache=True, error_model="numpy")
def move_walls(
    walls,
    particles,
    membranes,
    pressure,
    normal_stiffness,
    membrane_radius,
    time_step,
    stage_time=0.0,
):
    """Advance every active wall by one step; returns the work the walls did on the specimen, J.

    A velocity wall starts from rest and reaches its speed linearly over ``speed_ramp_time``
    (stage time ``stage_time`` [s]): a step in the wall speed sends an impact through the
    specimen. The work is the trapezoidal rule on the wall's normal force over its
    displacement; the
    force from the previous evaluation is the start value, the end value is added by
    ``wall_work_end`` after the new forces are known.
    """
    work = 0.0
    for w in range(4):
        if walls.active[w] == 0:
            walls.inward_velocity[w] = 0.0
            continue
        mode = walls.mode[w]
        speed = 0.0
        if mode == VELOCITY:
            moved = INWARD_SIGN[w] * (walls.position[w] - walls.origin[w])
            left_to_go = walls.max_displacement[w] - moved
            if left_to_go > 0.0:
                target = walls.speed[w]
                ramp = walls.speed_ramp_time[w]
                if ramp > 0.0 and stage_time < ramp:
                    target *= stage_time / ramp
                speed = min(target, left_to_go / time_step)
        elif mode == FORCE:
            length = loaded_length(walls, particles, membranes, w, membrane_radius)
            target = pressure * length
            walls.target_force[w] = target
            contacts = max(walls.contacts[w], 1)
            error = target - walls.force[w]
            drive = error
            integral_time = walls.servo_integral_time[w]
            if integral_time > 0.0:
                drive += walls.servo_integral[w] / integral_time
            speed = drive / (normal_stiffness * contacts * walls.servo_time[w])
            limit = walls.servo_max_speed[w]
            if abs(speed) < limit:
                walls.servo_integral[w] += error * time_step
            speed = min(max(speed, -limit), limit)
        elif mode == FIXED:
            speed = 0.0
        walls.inward_velocity[w] = speed
        step = speed * time_step
        walls.position[w] += INWARD_SIGN[w] * step
        work += 0.5 * (walls.force[w] - walls.membrane_force[w]) * step
    return work


@njit(cache=True, error_model="numpy")
def wall_work_end(walls, time_step):
    """Second half of the trapezoidal wall work: new normal force of the grains times this
    step's move, J (the chain ends' work is counted by ``chain_end_reactions``)."""
    work = 0.0
    for w in range(4):
        if walls.active[w] == 1:
            grains = walls.force[w] - walls.membrane_force[w]  # chain ends: their own work
            work += 0.5 * grains * walls.inward_velocity[w] * time_step
    return work
