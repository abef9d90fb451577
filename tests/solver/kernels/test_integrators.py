"""Velocity Verlet and Gear-5: energy conservation without damping, convergence order on a
damped oscillator, and the Gear-5 step against the textbook Nordsieck predictor-corrector."""

import math

import numpy as np
import pytest

from solver import Simulation

KN = 1.5e6


# --- energy conservation ----------------------------------------------------------------------


def gas_energy_drift(dem, integrator, steps=100_000, every=1000):
    """150 disks (r 0.5-1 mm, area fraction 0.32) with random velocities (sigma 1 m/s)
    between fixed walls, mu = 0, gamma = 0, dt = dt_c / 1000: the largest relative change of
    kinetic plus elastic energy over the records, and the mean relative change of the
    disks' kinetic energies (how much the collisions redistributed)."""
    particles, box = dem.lattice(15, 10, 2.4e-3, (0.5 / 2.4, 1.0 / 2.4), 0, speed=1.0)
    dt = dem.critical_time_step(0.5e-3) / 1000
    sc = dem.scene(
        particles,
        dt,
        integrator=integrator,
        box=box,
        normal_damping=0.0,
        tangential_damping=0.0,
        friction={"particle_particle": 0.0, "particle_wall": 0.0},
    )
    assert min(particles["radius"]) >= 0.5e-3
    sim = Simulation(sc)
    sim.start()

    def energy():
        rec = sim.measure()
        return rec["kinetic_translational"] + rec["kinetic_rotational"] + rec["elastic_energy"]

    p = sim.particles
    ke0 = 0.5 * p.mass * (p.velocity[:, 0] ** 2 + p.velocity[:, 1] ** 2)
    e0 = energy()
    drift = 0.0
    contacts = 0
    for _ in range(steps // every):
        sim.advance(every)
        drift = max(drift, abs(energy() - e0) / e0)
        contacts += int(np.count_nonzero(sim.neighbours.normal_force))
        contacts += int(np.count_nonzero(sim.walls.normal_force_pair))
    ke1 = 0.5 * p.mass * (p.velocity[:, 0] ** 2 + p.velocity[:, 1] ** 2)
    exchanged = np.abs(ke1 - ke0).sum() / ke0.sum()
    return drift, exchanged, contacts


def test_verlet_conserves_energy_without_damping(dem):
    """1e5 steps: |E - E0| / E0 < 1e-6 at every record (measured 2.1e-7). The error of a
    collision in velocity Verlet is O(dt^2) with a sign set by where in a step the contact
    begins and ends (the force has a kink at h = 0), so the drift is a random walk over
    the collisions: dt must be small against dt_c for 1e-6 (in a slower gas of the same
    disks: 1.3e-6 at dt_c / 300, 1.6e-4 at dt_c / 50)."""
    drift, exchanged, contacts = gas_energy_drift(dem, "verlet")
    print(f"\nVerlet energy drift over 1e5 steps at dt_c/1000: {drift:.3e}")
    assert exchanged > 0.5, "the collisions must redistribute the energy"
    assert contacts > 20
    assert drift < 1e-6


def test_gear5_energy_drift_is_small_without_damping(dem):
    """Gear-5 is not symplectic; its drift over the same run is measured at 2.0e-7
    (Verlet 2.1e-7) and asserted below a loose 2e-6."""
    drift, exchanged, _ = gas_energy_drift(dem, "gear5")
    print(f"\nGear-5 energy drift over 1e5 steps at dt_c/1000: {drift:.3e}")
    assert exchanged > 0.5
    assert drift < 2e-6


# --- convergence order ------------------------------------------------------------------------

RADIUS = 0.5e-3
PRELOAD = 0.01 * RADIUS  # overlap with each wall at rest
Y0 = 0.5 * PRELOAD  # initial displacement; the disk never leaves either wall


class PinchedDisk:
    """A disk pressed between the bottom and top walls (overlap PRELOAD with each), no clip:
    y'' = -omega0^2 y - 2 zeta y' with omega0^2 = 2 k_n / m and zeta = gamma_n (each wall
    gives -gamma m v). Released from y = Y0 at rest; compared at T = 1.37 damped periods
    (a generic phase: at whole periods errors in phase cancel to higher order)."""

    def __init__(self, dem, gamma):
        self.dem = dem
        self.gamma = gamma
        self.mass = dem.disk_mass(RADIUS)
        self.omega0 = math.sqrt(2 * KN / self.mass)
        self.zeta = gamma
        self.omega = math.sqrt(self.omega0**2 - self.zeta**2)
        self.root = complex(-self.zeta, self.omega)
        self.amplitude = complex(Y0, -self.zeta * Y0 / self.omega)
        self.duration = 1.37 * 2 * math.pi / self.omega

    def derivative(self, k, t=0.0):
        """d^k y / dt^k of the exact solution at t."""
        return (self.amplitude * self.root**k * np.exp(self.root * t)).real

    def error(self, integrator, steps, alpha0=None, exact_start=False):
        """|y_num(T) - y(T)| / Y0 with dt = T / steps. ``exact_start``: the Gear derivatives
        r3..r5 set from the exact solution (the solver starts them at zero)."""
        dt = self.duration / steps
        dem = self.dem
        sc = dem.scene(
            dem.disks([0.0], [Y0], [RADIUS]),
            dt,
            integrator=integrator,
            alpha0=alpha0,
            normal_damping=self.gamma,
            clip_normal_force=False,
            box={"left": -1.0, "right": 1.0, "bottom": PRELOAD - RADIUS, "top": RADIUS - PRELOAD},
        )
        sim = Simulation(sc)
        sim.start()
        if exact_start:
            for k in (3, 4, 5):
                sim.particles.gear[k, 0, 1] = self.derivative(k) * dt**k / math.factorial(k)
        sim.advance(steps)
        assert sim.walls.normal_force_pair[0, 2] > 0 and sim.walls.normal_force_pair[0, 3] > 0
        return abs(sim.particles.position[0, 1] - self.derivative(0, self.duration)) / Y0


def observed_order(errors, steps):
    return -np.polyfit(np.log(steps), np.log(errors), 1)[0]


# Gear-5 as a linear map on the Nordsieck vector (r0..r5) for y'' = -omega0^2 y - 2 zeta y':
# predict g <- P g (Pascal), evaluate a at the predicted r0 and r1 / dt, correct
# g <- g + alpha (dt^2/2 a - r2). One force evaluation: g_new = (I + alpha c^T) P g.
PASCAL = np.array([[math.comb(j, i) for j in range(6)] for i in range(6)], float)


def gear_map(dt, omega0, zeta, alpha0):
    alpha = np.array([alpha0, 251 / 360, 1.0, 11 / 18, 1 / 6, 1 / 60])
    c = np.array([-0.5 * (omega0 * dt) ** 2, -zeta * dt, -1.0, 0.0, 0.0, 0.0])
    return (np.eye(6) + np.outer(alpha, c)) @ PASCAL


def principal_root_order(omega0, zeta, alpha0):
    """Global order from the principal root: |lambda(dt) - exp(mu dt)| ~ dt^(p+1)."""
    root = complex(-zeta, math.sqrt(omega0**2 - zeta**2))
    dts = np.array([0.1, 0.05, 0.025, 0.0125]) / omega0
    errors = []
    for dt in dts:
        eig = np.linalg.eigvals(gear_map(dt, omega0, zeta, alpha0))
        errors.append(np.min(np.abs(eig - np.exp(root * dt))))
    return np.polyfit(np.log(dts), np.log(errors), 1)[0] - 1.0


@pytest.fixture(scope="module")
def damped(dem):
    """gamma = 1e4 1/s: zeta / omega0 = 0.26, strongly velocity-dependent forces."""
    return PinchedDisk(dem, 1.0e4)


def test_verlet_is_second_order_on_a_damped_oscillator(damped):
    """Observed 2.00 (errors 6.2e-4 .. 9.8e-6 for 100 .. 800 steps): the damping force is
    evaluated at v(t) + a(t) dt, a second-order estimate of v(t + dt)."""
    steps = [100, 200, 400, 800]
    errors = [damped.error("verlet", n) for n in steps]
    order = observed_order(errors, steps)
    print(f"\nVerlet order {order:.3f}, errors {errors}")
    assert 1.9 < order < 2.1


@pytest.mark.parametrize("alpha0", [3 / 16, 3 / 20])
def test_gear5_as_started_is_second_order_on_a_damped_oscillator(damped, alpha0):
    """Observed 2.00 for both alpha0 (errors 2.5e-5 .. 4.0e-7 for 100 .. 800 steps, 25x
    below Verlet's, and equal for 3/16 and 3/20 to three digits). The order is set by the
    start: the solver starts r3 = r4 = r5 = 0, and the missing third derivative
    (y''' != 0 at t = 0 with damping) enters the corrected velocity as an O(dt^2) error that
    the damped oscillation carries to T. The linear map of the scheme gives the same 2.
    The same happens at every contact onset, where the force has a kink."""
    steps = [100, 200, 400, 800]
    errors = [damped.error("gear5", n, alpha0) for n in steps]
    order = observed_order(errors, steps)
    print(f"\nGear-5 (alpha0 = {alpha0}) order as started {order:.3f}, errors {errors}")
    assert 1.9 < order < 2.1
    assert errors[0] < 0.1 * damped.error("verlet", steps[0])


@pytest.mark.parametrize(
    "gamma, alpha0, steps, theory, measured",
    [
        pytest.param(1.0e4, 3 / 16, [100, 200, 400, 800], 5, 4.92, id="damped-3/16"),
        pytest.param(1.0e4, 3 / 20, [100, 200, 400, 800], 5, 4.90, id="damped-3/20"),
        pytest.param(0.0, 3 / 16, [300, 600, 1200, 2400], 5, 4.93, id="undamped-3/16"),
        pytest.param(0.0, 3 / 20, [50, 100, 200, 400], 6, 6.08, id="undamped-3/20"),
    ],
)
def test_gear5_order_with_an_exact_start(dem, gamma, alpha0, steps, theory, measured):
    """With r3..r5 started from the exact solution the order is that of the scheme itself,
    from the principal root of its linear map (computed here): 5 with velocity-dependent
    forces for both alpha0 (3/16 and 3/20 differ only in the error constant, 3/20's about
    20 % smaller), and for position-only forces 5 with alpha0 = 3/16 but 6 with 3/20. So the two
    alpha0 differ in order only without damping, where 3/20 is the better one; the folklore
    (3/16 for position-only forces, 3/20 for velocity-dependent ones) does not hold for this
    one-evaluation (PEC) scheme. Observed orders: see ``measured``."""
    case = PinchedDisk(dem, gamma)
    assert round(principal_root_order(case.omega0, case.zeta, alpha0)) == theory
    errors = [case.error("gear5", n, alpha0, exact_start=True) for n in steps]
    order = observed_order(errors, steps)
    print(f"\nGear-5 alpha0 = {alpha0}, gamma = {gamma}: order {order:.3f}, errors {errors}")
    assert order == pytest.approx(measured, abs=0.15)
    assert abs(order - theory) < 0.25


@pytest.mark.parametrize("alpha0", [3 / 16, 3 / 20])
def test_gear5_step_is_the_textbook_predictor_corrector(damped, alpha0):
    """The solver's Gear-5 on the pinched disk equals the linear Nordsieck map above applied
    N times to the solver's starting vector (x, v dt, a dt^2/2, 0, 0, 0), to round-off."""
    steps = 150
    dt = damped.duration / steps
    start = np.array([Y0, 0.0, 0.5 * dt**2 * (-(damped.omega0**2) * Y0), 0.0, 0.0, 0.0])
    model = np.linalg.matrix_power(gear_map(dt, damped.omega0, damped.zeta, alpha0), steps)
    y_model = (model @ start)[0]
    error = damped.error("gear5", steps, alpha0)
    y_exact = damped.derivative(0, damped.duration)
    assert abs(y_model - y_exact) / Y0 == pytest.approx(error, rel=1e-6)


def spectral_radius(omega_dt, alpha0, damping_ratio=0.0):
    """Largest |eigenvalue| of the Gear-5 map; damping_ratio = zeta / omega0."""
    return np.max(np.abs(np.linalg.eigvals(gear_map(omega_dt, 1.0, damping_ratio, alpha0))))


def test_gear5_undamped_stability_limit():
    """STUDY section 7: the undamped limit is about omega dt = 0.31 (alpha0 = 3/16; the linear
    map equals the solver's step, test above). Below it the scheme damps slightly; above it
    an oscillation grows (by 1.31 a step at omega dt = 1, which the energy-guard test uses).
    With alpha0 = 3/20 the undamped scheme is weakly unstable at any step: growth
    1 + 7e-10 a step at omega dt = 0.1, 1 + 1.8e-7 at 0.2 (harmless with damping)."""
    assert spectral_radius(0.31, 3 / 16) < 1.0 < spectral_radius(0.32, 3 / 16)
    assert spectral_radius(1.0, 3 / 16) == pytest.approx(1.311, abs=1e-3)
    for omega_dt in (0.05, 0.1, 0.2, 0.3):
        assert spectral_radius(omega_dt, 3 / 16) <= 1.0
        assert spectral_radius(omega_dt, 3 / 20) > 1.0
    assert spectral_radius(0.2, 3 / 20) - 1.0 == pytest.approx(1.8e-7, rel=0.05)
    # the paper's damping (gamma = 500 1/s: zeta / omega0 = 0.009 for r = 0.5 mm on a
    # wall) makes 3/20 stable at the paper's omega dt = 0.0027 (dt = 1e-7 s)
    assert spectral_radius(0.0027, 3 / 20, damping_ratio=0.009) < 1.0
