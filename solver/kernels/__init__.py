"""Numerical kernels: numba ``@njit(cache=True, error_model="numpy")`` functions on arrays, no I/O.

contact.py      the contact law          neighbours.py  cell and Verlet lists
forces.py       pair and wall forces      membrane.py    bonds, pressure, chain ends
walls.py        wall motion and servo     integrators.py Verlet and Gear-5
step.py         the time loop             diagnostics.py record-time measurements
state.py        the array containers      placement.py   specimen placement
"""
