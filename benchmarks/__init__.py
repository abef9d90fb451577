"""Benchmark of the DEM time step: ``python -m benchmarks`` (docs/benchmark.md).

Measures, single-threaded, the cost of ``Simulation.advance`` on the 2658-disk reference
specimen (5 cm x 10 cm box, four frictionless walls moving inward at 0.01 m/s) for Verlet,
Gear-5 and a frictionless Verlet scene, the per-contact cost in a dense packing, the cost per
particle-step of periodically tiled specimens of 1e4 to 1e6 disks, and the JIT compile time
(cold and cached, each in a fresh interpreter). ``--profile`` times the kernels of one step
one by one instead. This is a command, not a test: it asserts nothing about the numbers.

Not part of the installed package (the wheel ships ``solver`` and ``pipeline``): run it from
the repository root. Who owns what: ``cases`` (reference specimen, tiling, configurations,
scenes), ``timing`` (timed runs, records, compile time), ``profile`` (per-kernel times),
``report`` (text output, machine and code version), ``minimal`` (the calibration kernel),
``cli`` (the command line).
"""
