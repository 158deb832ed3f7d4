"""Outside physics for the FDI benchmark: logs from NTNU Marine Cybernetics' MCSimPython hulls.

MCSimPython (PyPI `mcsimpython`, GPL-3.0-or-later) gives the hull: its 6-DOF DP model (rigid-body and added mass,
potential and viscous damping, restoring), first-order wave loads from its force RAOs and second-order slow drift
from its QTFs (Newman's approximation), on JONSWAP seas. Around it this package puts what no one here had tuned the
detector on: its own wind (a drillship-like coefficient table and a Harris gust spectrum, not Blendermann's form, not
the project simulator's Gauss-Markov gusts), its own DP controller, wave filter and azimuth allocation, thruster lag,
and the failure injected between the thrusters and the hull. It takes nothing from `dpfdi_batch`.

Only the benchmark imports it (`pip install '.[bench]'`); the `dpfdi_batch` package never does, so the tool stays
MIT. See `docs/BENCHMARKS.md`, "Outside physics".
"""
