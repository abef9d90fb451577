"""Rigid-wall motion: fixed, prescribed inward velocity up to a displacement, force servo,
or a rigid body under pressure.

Wall k is the line x = position[k] (left, right) or y = position[k] (bottom, top) with an
inward normal. The force servo (as in PFC) sets the inward speed
v = (e + E / tau_i) / (k_n max(n_contacts, 1) tau), e = F_target - F, E = integral of e dt,
bounded by a maximum speed. The gain is a relaxation time tau [s], not a per-step fraction,
so a run does not change with the time step. The integral term (integral time tau_i; 0 turns
it off) removes the lag a purely proportional servo keeps while the specimen moves the wall
at a steady speed (a side wall during shear lags by k_n n_c tau v otherwise); it is not
integrated while the speed bound holds the wall (no wind-up).

A pressure wall (STUDY section 8) is a rigid body of mass M_w on its normal, loaded like a
membrane particle: (M_w + m_ends) a = p(t) L(t) - F - rate M_w v, F the normal force of the
grains and the chain ends on it, m_ends the mass of the chain ends that ride on it (their
vertical motion is the wall's, so their inertia is the wall's too). It is integrated by
velocity Verlet in two halves around the force evaluation: :func:`move_walls` moves it by
v dt + a dt^2 / 2, :func:`pressure_walls_correct` takes the new force and updates v and a.
Its work on the specimen is internal: the work counted is the pressure's on the wall, and
the wall's kinetic energy enters the energy balance.
"""

from numba import njit

from .state import BOTTOM, FIXED, FORCE, LEFT, PRESSURE, RIGHT, TOP, VELOCITY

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
        if mode == PRESSURE:
            # Verlet's drift; the work is the load's, from its value at the step's start
            step = (walls.rigid_velocity[w] + 0.5 * walls.rigid_acceleration[w] * time_step) * (
                time_step
            )
            walls.inward_velocity[w] = step / time_step  # the step's mean: contacts, chain ends
            walls.position[w] += INWARD_SIGN[w] * step
            work += 0.5 * walls.target_force[w] * step
            continue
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
        if walls.active[w] == 1 and walls.mode[w] != PRESSURE:
            grains = walls.force[w] - walls.membrane_force[w]  # chain ends: their own work
            work += 0.5 * grains * walls.inward_velocity[w] * time_step
    return work


@njit(cache=True, error_model="numpy")
def riding_mass(wall, particles, membranes):
    """Mass [kg] of the membrane chain ends that ride on ``wall`` (bottom: first particles,
    top: last particles of the chains; none on the side walls)."""
    mass = 0.0
    if wall == BOTTOM or wall == TOP:
        for c in range(membranes.chain_first.shape[0]):
            i = membranes.chain_first[c] if wall == BOTTOM else membranes.chain_last[c]
            mass += particles.mass[i]
    return mass


@njit(cache=True, error_model="numpy")
def _pressure_wall_acceleration(walls, particles, membranes, wall, load, velocity):
    """Inward acceleration [m/s^2] of a pressure wall under ``load`` [N] at ``velocity``."""
    inertia = walls.mass[wall] + riding_mass(wall, particles, membranes)
    damping = walls.damping[wall] * walls.mass[wall] * velocity
    return (load - walls.force[wall] - damping) / inertia


@njit(cache=True, error_model="numpy")
def pressure_walls_start(walls, particles, membranes, pressure, membrane_radius):
    """Load p L [N] and acceleration of every pressure wall from the current forces (the
    start of a run or of a stage); their velocities stay as they are."""
    for w in range(4):
        if walls.active[w] == 1 and walls.mode[w] == PRESSURE:
            load = pressure * loaded_length(walls, particles, membranes, w, membrane_radius)
            walls.target_force[w] = load
            walls.rigid_acceleration[w] = _pressure_wall_acceleration(
                walls, particles, membranes, w, load, walls.rigid_velocity[w]
            )


@njit(cache=True, error_model="numpy")
def pressure_walls_correct(walls, particles, membranes, pressure, membrane_radius, time_step):
    """Verlet's kick for every pressure wall, after the forces at the step's end are known.

    The damping acts at v + a dt, as the grains' dashpots do (``verlet_predict``). Returns
    (work of the loads p L over the step, second trapezoidal half [J], energy the damping
    dissipated [J]).
    """
    work = 0.0
    lost = 0.0
    for w in range(4):
        if walls.active[w] == 0 or walls.mode[w] != PRESSURE:
            continue
        load = pressure * loaded_length(walls, particles, membranes, w, membrane_radius)
        velocity = walls.rigid_velocity[w]
        acceleration = walls.rigid_acceleration[w]
        estimate = velocity + acceleration * time_step
        new_acceleration = _pressure_wall_acceleration(
            walls, particles, membranes, w, load, estimate
        )
        new_velocity = velocity + 0.5 * (acceleration + new_acceleration) * time_step
        step = walls.inward_velocity[w] * time_step
        work += 0.5 * load * step
        rate = walls.damping[w] * walls.mass[w]
        lost += 0.5 * rate * (velocity + new_velocity) * step
        walls.target_force[w] = load
        walls.rigid_velocity[w] = new_velocity
        walls.rigid_acceleration[w] = new_acceleration
    return work, lost


@njit(cache=True, error_model="numpy")
def pressure_walls_kinetic_energy(walls):
    """Kinetic energy [J] of the pressure walls (their riding chain ends are particles)."""
    energy = 0.0
    for w in range(4):
        if walls.active[w] == 1 and walls.mode[w] == PRESSURE:
            energy += 0.5 * walls.mass[w] * walls.rigid_velocity[w] ** 2
    return energy
