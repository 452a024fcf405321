"""The ParaView / OVITO output of a casting case: ``OUT/paraview/``.

* ``metal_NNNN.vtu``: one file per dump frame, the metal particles as vertices with point
  data velocity (vector), speed, rho, pressure (the Tait EOS of the run), surface (1 on the
  free surface), fill_time (when metal first reached the lattice site the particle is on;
  -1 outside the cavity's sites), and T and solid_fraction with ``[thermal]``;
* ``metal.pvd``: the time series (ParaView: File > Open > metal.pvd, one click);
* ``mould.vtu``: the wall particles with first_arrival (s; -1: never reached),
  casting_surface (1 for the first wall layer bounding the casting).

Written with meshio (a small, well-kept reader/writer of mesh formats with no VTK build
behind it; pyvista would pull in the whole of VTK for the same files).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np


def _vertices(n: int):
    return [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))]


def write_series(out: Path, frames, times, lat, hist, arrival, meta) -> dict:
    """Write the series; returns {"pvd": ..., "mould": ..., "frames": N} (paths relative to
    ``out``)."""
    import meshio

    d = Path(out) / "paraview"
    d.mkdir(exist_ok=True)
    for old in d.glob("metal_*.vtu"):
        old.unlink()
    rho0, c0, gamma = meta["rho0"], meta["c0"], 7.0
    B = rho0 * c0 * c0 / gamma
    first = hist["first"]
    entries = []
    for k, (fr, t) in enumerate(zip(frames, times)):
        x = fr["x"]
        site = lat.site_of(x)
        ft = np.where(site >= 0, first[np.maximum(site, 0)], -1.0)
        pd = {"velocity": fr["v"], "speed": np.linalg.norm(fr["v"], axis=1),
              "id": fr["id"].astype(np.int64), "fill_time": ft}
        if "c_rho" in fr:
            pd["rho"] = fr["c_rho"]
            pd["pressure"] = B * ((fr["c_rho"] / rho0) ** gamma - 1.0)
        if "c_fill[1]" in fr:
            pd["surface"] = fr["c_fill[1]"]
        if "f_therm[1]" in fr:
            pd["T"] = fr["f_therm[1]"]
            pd["solid_fraction"] = fr["f_therm[2]"]
        name = f"metal_{k:04d}.vtu"
        meshio.write(d / name, meshio.Mesh(x, _vertices(len(x)), point_data=pd),
                     file_format="vtu", binary=True)
        entries.append((float(t), name))
    pvd = ['<?xml version="1.0"?>',
           '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
           "  <Collection>"]
    pvd += [f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(n)}/>'
            for t, n in entries]
    pvd += ["  </Collection>", "</VTKFile>", ""]
    (d / "metal.pvd").write_text("\n".join(pvd))
    res = {"pvd": "paraview/metal.pvd", "frames": len(entries)}
    if arrival is not None and len(arrival):
        from .answers import casting_surface

        x = arrival[:, 2:5]
        meshio.write(d / "mould.vtu", meshio.Mesh(x, _vertices(len(x)), point_data={
            "first_arrival": arrival[:, 5],
            "casting_surface": casting_surface(lat, arrival).astype(np.int8),
            "id": arrival[:, 0].astype(np.int64)}), file_format="vtu", binary=True)
        res["mould"] = "paraview/mould.vtu"
    return res
