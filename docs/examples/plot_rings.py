"""
Colliding rubber rings, coarse
==============================

The paper's rings (section 4.3) at a coarse Δp = 0.4 cm, ε = 0.2 with the principal-axis
stress rule: the rings' centres of mass approach, the rings compress, and rebound.  The run
reports ``rebound_status`` and the restitution (NaN if a run ends before the rebound).
"""
import matplotlib.pyplot as plt

import simulate

ds = simulate.run("rings", dp=0.4, t_end=100.0, snapshot_every=10.0, eps=0.2,
                  stress_rule="principal", progress=False)
t, v = ds.step_time.values, ds.com_v_axial.values
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(t, v[:, 0], label="ring 0 (starts on the left)")
ax.plot(t, v[:, 1], label="ring 1")
ax.axvline(ds.attrs["t_max_compression"], color="0.5", ls=":", label="maximum compression")
ax.set_xlabel("t [cm/c₀]")
ax.set_ylabel("centre-of-mass axial velocity [c₀]")
ax.set_title(f"rebound {ds.attrs['rebound_status']}, restitution "
             f"{ds.attrs['restitution']:.3f}", fontsize=10)
ax.legend(fontsize=8)
fig.tight_layout()
