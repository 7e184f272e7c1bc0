"""
The 1D extreme expansion
========================

The paper's 1D expansion (section 4.1) with ε = 0.2, run by the solver to t = 1.5 on a
coarse chain: the velocity stays the exact ζ(t)x of (4.3) in the interior.
"""
import matplotlib.pyplot as plt

import simulate

ds = simulate.run("expansion_1d", eps=0.2, t_end=1.5, progress=False)
x, v = ds.x.isel(time=-1).squeeze(), ds.v.isel(time=-1).squeeze()
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(x, v, ".", ms=3)
ax.set_xlabel(f"x [{ds.x.attrs.get('units', 'length')}]")
ax.set_ylabel(f"v [{ds.v.attrs.get('units', 'length/time')}]")
ax.set_title(f"1D expansion, ε = 0.2, t = {float(ds.time[-1]):.2f}")
fig.tight_layout()
