"""Test-suite settings: the solver's compiled loops run on one thread unless a test asks
for more (``simulate.run(..., threads=2)``): the physics tests do not depend on the thread
count (a test checks 1 and 2 threads agree to round-off), one thread compiles the serial
form of each loop only (less than half the compile time of the parallel one), and the
suite's own processes (dask workers) do not compete for the two cores."""
import os

os.environ.setdefault("SIMULATE_THREADS", "1")
