"""
A box sinking into a tank, coarse
=================================

The paper's Fig. 14 at a coarse Δp = 0.02 m (about a third of the default scene's
particles): a box of 20 kg per metre of span, released with its bottom touching the water,
sinks; without and with the artificial pressure (ε = 0 above, ε = 0.2 below). The fluid's
velocity at t = 0.28 s, coloured by speed. In the paper the box has dropped from 0.2 m to
0.1 m by then; here it starts higher (0.24 m at this Δp: the contact rule of the scene)
and has dropped about 0.095 m (the lines printed below). The two runs differ by about a
millimetre: the artificial pressure changes little in this flow (``docs/sinking_box.md``
has the runs at finer Δp).
"""
import simulate
from figures.tank_figs import fig14

runs = [simulate.run("sinking_box", dp=0.02, eps=eps, t_end=0.28, progress=False)
        for eps in (0.0, 0.2)]
fig = fig14(*runs, t=0.28)

for ds in runs:
    bottom = ds.box_bottom.values
    print(f"eps = {ds.attrs['param_eps']:g}: {ds.attrs['n_particles']} particles, "
          f"{ds.attrs['steps_done']} steps, box bottom {bottom[0]:.3f} m at t = 0, "
          f"{float(ds.box_bottom.sel(time=0.28, method='nearest')):.3f} m at t = 0.28 s")
