"""Casting cases for any mould: ``sphcast fill CASE.toml``.

* :mod:`sphcast.casting.case`: the case file (keys, units, presets, checks);
* :mod:`sphcast.casting.geometry`: the mould in the simulation's frame, its lattice, the
  casting's cells, the inlet's checks and the thinnest section;
* :mod:`sphcast.casting.deck`: the LAMMPS deck ``OUT/in.casting`` a case runs;
* :mod:`sphcast.casting.answers`: the casting answers (fill sequence, fill curve, last to
  fill, entrainment risk, summary.json, report.md) from any mould's output;
* :mod:`sphcast.casting.vtk`: the ParaView / OVITO time series (``.vtu`` + ``.pvd``);
* :mod:`sphcast.casting.run`: preparing, running, resuming a case;
* :mod:`sphcast.casting.step_plate`: the shipped 3-step plate example's geometry;
* :mod:`sphcast.casting.fill`: the ``sphcast fill`` command (case files and plain decks) and
  the plate deck's analysis;
* :mod:`sphcast.casting.mould`: a watertight STL to dummy wall particles (``sphcast mould``);
* :mod:`sphcast.casting.plate`: the paper's bottom-gated plate (``sphcast plate-stl``);
* :mod:`sphcast.casting.mound_compare`: the plate's mound over the ingate across runs.

See docs/casting.md.
"""
