"""Linear spring-dashpot contact law with a Coulomb slider (STUDY section 2, paper eqs 7-12).

One implementation serves particle-particle, particle-membrane and particle-wall contacts:
a wall is a particle of infinite radius and mass, so the caller passes ``reduced_mass = m_i``.

Sign conventions: the normal ``n`` points to particle i, the tangent ``t`` is ``n`` rotated
by +90 degrees. ``normal_velocity`` is (v_i - v_j).n (negative while approaching),
``tangential_velocity`` is the relative velocity of i against j at the contact point along t.
"""

from numba import njit


@njit(cache=True, inline="always", error_model="numpy")
def contact_force(
    overlap,
    normal_velocity,
    tangential_velocity,
    normal_step_velocity,
    tangential_step_velocity,
    tangential_spring,
    previous_tangential_force,
    reduced_mass,
    normal_stiffness,
    tangential_stiffness,
    normal_damping,
    tangential_damping,
    friction,
    clip_normal_force,
    time_step,
):
    """Normal and tangential force on particle i of one contact.

    Parameters (SI): overlap h [m] (> 0 in contact); normal_velocity, tangential_velocity
    [m/s]: relative velocities at which the forces are evaluated; normal_step_velocity,
    tangential_step_velocity [m/s]: the relative velocities averaged over the step (the
    tangential one times the time step increments the spring; both give the dissipated
    power, which keeps the energy balance second order); tangential_spring: accumulated
    tangential elongation before the step [m]; previous_tangential_force [N]: the force of
    the last step (0 for a new contact); reduced_mass [kg]; stiffnesses [N/m]; damping
    coefficients gamma [1/s] (force -gamma * m_ij * v); friction coefficient mu [-];
    clip_normal_force: no cohesion; time_step [s].

    Returns ``(normal_force, tangential_force, tangential_spring, dissipated)``:
    forces on i along +n and +t [N], the updated spring elongation [m] and the energy
    dissipated in the contact during this step [J] (dashpots, the zero clip, the slider).

    With ``friction == 0`` the tangential force is zero and no tangential work is done.
    When the trial tangential force exceeds mu*F_n the contact slides: the force is capped and
    the spring is set back so that spring and dashpot together give the capped force (the
    LAMMPS/LIGGGHTS rule; resetting the spring alone makes the force jump).
    """
    dashpot_n = normal_damping * reduced_mass * normal_velocity
    normal_force = normal_stiffness * overlap - dashpot_n
    if clip_normal_force and normal_force < 0.0:
        normal_force = 0.0
        # the spring energy k h^2/2 is lost as the clipped contact opens
        dissipated = normal_stiffness * overlap * normal_step_velocity * time_step
    else:
        dissipated = dashpot_n * normal_step_velocity * time_step
    if friction <= 0.0:
        return normal_force, 0.0, 0.0, dissipated

    increment = tangential_step_velocity * time_step
    approach = -normal_step_velocity * time_step  # overlap gained over the step
    if overlap < approach:
        # the surfaces met during this step: only the part of the step in contact stretches
        # the spring (counting the whole step makes the tangential impulse first order in dt)
        increment *= overlap / approach
    spring = tangential_spring + increment
    dashpot = tangential_damping * reduced_mass * tangential_velocity
    tangential_force = -tangential_stiffness * spring - dashpot
    cap = friction * normal_force
    if abs(tangential_force) > cap:
        tangential_force = cap if tangential_force > 0.0 else -cap
        spring = -(tangential_force + dashpot) / tangential_stiffness
    # tangential dissipation = work the bodies did on the contact (trapezoidal in the force,
    # which is what the integrator's kinetic energy sees) minus the change of spring energy;
    # this covers the dashpot and the slider alike
    work_on_contact = (
        -0.5
        * (previous_tangential_force + tangential_force)
        * (tangential_step_velocity * time_step)
    )
    dissipated += work_on_contact - 0.5 * tangential_stiffness * (
        spring * spring - tangential_spring * tangential_spring
    )
    return normal_force, tangential_force, spring, dissipated
