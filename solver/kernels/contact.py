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
    tangential_increment,
    tangential_spring,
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
    [m/s]; time_step [s]; tangential_increment: relative tangential displacement of the contact point over
    this step [m]; tangential_spring: accumulated tangential elongation before the step [m];
    reduced_mass [kg]; stiffnesses [N/m]; damping coefficients gamma [1/s] (force
    -gamma * m_ij * v); friction coefficient mu [-]; clip_normal_force: no cohesion.

    Returns ``(normal_force, tangential_force, tangential_spring, dissipated)``:
    forces on i along +n and +t [N], the updated spring elongation [m] and the energy
    dissipated in the contact during this step [J] (dashpots, the zero clip, the slider).

    With ``friction == 0`` the tangential force is zero and no tangential work is done.
    When the trial tangential force exceeds mu*F_n the contact slides: the force is capped and
    the spring is set back so that spring and dashpot together give the capped force (the
    LAMMPS/LIGGGHTS rule; resetting the spring alone makes the force jump).
    """
    normal_force = normal_stiffness * overlap - normal_damping * reduced_mass * normal_velocity
    if clip_normal_force and normal_force < 0.0:
        normal_force = 0.0
        # the clipped spring energy k h^2/2 is lost as the contact opens
        dissipated = normal_stiffness * overlap * normal_velocity * time_step
    else:
        dissipated = normal_damping * reduced_mass * normal_velocity * normal_velocity * time_step
    if friction <= 0.0:
        return normal_force, 0.0, 0.0, dissipated

    spring = tangential_spring + tangential_increment
    dashpot = tangential_damping * reduced_mass * tangential_velocity
    tangential_force = -tangential_stiffness * spring - dashpot
    cap = friction * normal_force
    if abs(tangential_force) > cap:
        tangential_force = cap if tangential_force > 0.0 else -cap
        reset = -(tangential_force + dashpot) / tangential_stiffness
        # the slider releases the spring energy the set-back removes
        dissipated += 0.5 * tangential_stiffness * (spring * spring - reset * reset)
        spring = reset
    dissipated += dashpot * tangential_velocity * time_step
    return normal_force, tangential_force, spring, dissipated
