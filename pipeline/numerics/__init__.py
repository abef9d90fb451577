"""Numerical accuracy and stability of the integrators (docs/numerics.md).

Two studies, both driven by the ``numerics_study`` block of the config:

*Work-precision* (rule ``accuracy``): for velocity Verlet and Gear-5 (alpha0 = 3/16, 3/20)
and time steps from dt_c/5 to dt_c/500 plus the paper's 1e-7 s,

- microscopic errors against closed-form solutions: a head-on collision of two equal disks
  (linear spring-dashpot, STUDY section 7: restitution coefficient and contact duration; with
  ``clip_normal_force`` false the solution is exact, with the clip the contact ends where
  F_n = 0, also in closed form) and an oblique disk-wall impact that slides throughout (the
  tangential impulse is mu times the normal impulse: rebound tangential velocity and spin);
- macroscopic errors of a small scenario-1 compaction against a reference run at a much
  smaller time step: the bottom-wall force curve F(u) (relative L2 difference on a common u
  grid), its final value, and the area fraction at which the force network forms; beside them
  the same quantities between replicate specimens (seed spread) and between the reference and
  a run perturbed at round-off level (the chaos floor: below it no time step can be judged);
- the run time of each configuration (``wall_clock_s`` of the run store; best of repeats).

*Stability map* (rule ``stability``): small systems under variations of the material,
loading and geometry, run for each integrator and dt/dt_c; each cell is stable, stopped by a
guard (with its message), refused, or blown up without a guard stop (NaN/inf, an overlap above
the guard bound, grains out of the specimen). The last must never happen: ``check_map``.
The largest stable dt/dt_c is compared with the linear stability of one contact
(``stability_limit``: spectral radius of the integrator's one-step map of a damped
oscillator, exactly as the solver implements it).

Who owns what:

============  ================================================================================
module        owns
============  ================================================================================
theory        the integrator labels, closed forms of one contact, spectral radius, stability
              limits of a scene's single-contact modes
metrics       error metrics: relative error, F(u) curves and their difference, pairwise spread
study         what both studies read from the config (no solver run: the rules import it):
              the config slice of their jobs, the cases, the specimens, the time steps;
              plain values for YAML/JSON
runs          the solver runs: loading the compiled kernels, timed runs into a store
micro         the two-disk collision and the oblique wall impact against the closed forms
accuracy      sweep, reference, spread, the macroscopic errors and the recommendation
stability     the cases, their specimens, running and classifying cells, stability limits
writers       the rules' outputs: tables, recommendation, figures, the no-garbage check
============  ================================================================================

Their scenes are made in :mod:`pipeline.scenarios`, like every other scene of the project.
SI units throughout (m, s, kg, N). Everything here is plain functions on dicts, numpy arrays
and pandas frames; the rules call them through thin scripts in ``pipeline/scripts``.
"""
