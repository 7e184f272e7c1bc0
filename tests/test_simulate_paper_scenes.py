"""Smoke test of ``python -m studies.paper_scenes`` at a tiny size, and the figures it draws."""
import os

from studies import paper_scenes


def test_paper_scenes_quick(tmp_path):
    rows = paper_scenes.main(["--out", str(tmp_path), "--quick", "--quiet"])
    names = set(os.listdir(tmp_path))
    for f in ("fig7_disk_eps0.png", "fig8_disk_eps0.2.png", "fig9_velocity_t2.26_hfollows.png",
              "fig10_velocity_t2.94_hfollows.png", "fig11_central_density_hfixed.png",
              "paper_scenes_table.txt", "disk_eps0.0_seed1e-06.nc"):
        assert f in names
    assert len(rows) == 2 + 8 + 1
    assert not [n for n in names if n.startswith(".tmp-")]
