"""The LAMMPS deck of a casting case, ``OUT/in.casting``: readable, commented, and rerun as
it is by ``mpirun -np N lmp -in OUT/in.casting`` from any folder (``-var out DIR`` writes
the output elsewhere, ``-var nsteps N`` runs N steps only).

The deck reads the mould the case's preparation wrote beside it (``data.mould``: the wall
particles with their normals; ``cavity.region``, ``casting.region``) and writes, into
``${out}``: ``log.lammps``, ``fill.txt`` (one row every ``thermo`` steps), ``metal.*.dump``
(every ``dump`` s of simulated time), ``wall.arrival`` (the first arrival of the metal at
every wall particle), ``restart.a``/``restart.b`` (every ``restart`` steps, in turn) and
``restart.end``; with ``[thermal]`` also ``thermal.txt``.
"""

from __future__ import annotations

import time
from pathlib import Path

from .case import G
from .geometry import Geometry, ideal_fill_time, pour_volume, sound_speed

#: fill.txt's columns (the plate deck's, then the casting's fill fraction).
FILL_COLUMNS = ("time fill mass_in vsurf_max frac_fast outside mass_injected atoms pour_held "
                "guarded pour_rate casting_fill")
#: A run that never reaches its end condition stops at this multiple of the ideal fill time
#: (plus 0.2 s): the metal froze, leaked or the pour is too slow (a misrun).
TMAX_FACTOR = 1.5


def _g(x: float) -> str:
    return f"{x:.10g}"


def table_expression(rows) -> str:
    """An equal-style expression of a piecewise-linear pour table (t, Q), holding the last
    rate after the last time."""
    terms = []
    for (t0, q0), (t1, q1) in zip(rows, rows[1:]):
        slope = (q1 - q0) / (t1 - t0)
        terms.append(f"(time>={_g(t0)})*(time<{_g(t1)})*({_g(q0)}+{_g(slope)}*(time-{_g(t0)}))")
    terms.append(f"(time>={_g(rows[-1][0])})*{_g(rows[-1][1])}")
    return "+".join(terms)


def write_deck(geo: Geometry, out: Path, source: str) -> Path:
    """Write ``out/in.casting`` for the case; returns its path."""
    case = geo.case
    ns = case.numerics_settings()
    c0, c0_why = sound_speed(geo)
    V = pour_volume(geo)
    t_ideal = ideal_fill_time(geo)
    tmax = TMAX_FACTOR * t_ideal + 0.2
    out = Path(out).resolve()
    gx, gy, gz = (_g(a) for a in case.gravity)
    cx, cy, cz = (_g(a) for a in case.centre)
    # the inlet half a spacing inside the opening, on its lattice
    ic = [a + 0.5 * case.dx * n for a, n in zip(case.centre, case.normal)]
    nx, ny, nz = (_g(a) for a in case.normal)
    if case.shape == "rectangle":
        shape = f"rect {' '.join(_g(a) for a in ic)} {nx} {ny} {nz} {_g(case.size[0])} {_g(case.size[1])}"
    else:
        shape = f"disc {' '.join(_g(a) for a in ic)} {nx} {ny} {nz} {_g(case.size[0])}"
    me = case.metal
    L = []
    w = L.append
    w(f"# sphcast casting deck: {source}")
    w(f"# Written by `sphcast fill` on {time.strftime('%Y-%m-%d %H:%M')}; rerun it as it is:")
    w("#     mpirun -np N lmp -in in.casting          (from any folder)")
    w("#   -var out DIR: write the output into DIR; -var nsteps N: run N steps only")
    w("# The mould (data.mould, cavity.region, casting.region) lies in ${case}. Units: SI.")
    w(f"variable case   index {out}")
    w(f"variable out    index {out}")
    w("variable nsteps index 0                # > 0: run this many steps, then stop")
    w("variable resume index no               # yes: continue from ${rfile} (sphcast fill --resume)")
    w("variable rfile  index ${out}/restart.a")
    w("")
    w(f"# the metal: {case.metal_name} (docs/casting.md, [metal])")
    w(f"variable rho0   equal {_g(me['density'])}     # kg/m^3")
    w(f"variable mu     equal {_g(me['viscosity'])}     # Pa s")
    w(f"variable vcrit  equal {_g(me['vcrit'])}     # m/s, Campbell's critical front speed")
    w("# the numerics")
    w(f"variable dx     equal {_g(case.dx)}     # particle spacing (m)")
    w("variable h      equal 1.2*${dx}")
    w(f"variable c0     equal {_g(c0)}     # sound speed (m/s): {c0_why}")
    w(f"variable g      equal {_g(G)}")
    w(f"variable Vcav   equal {_g(geo.cavity_volume)}     # the cavity's volume (m^3), the STL's")
    w(f"variable Vcast  equal {_g(geo.casting_volume)}     # the casting's volume (m^3): its cells")
    w(f"variable Vpour  equal {_g(V)}     # the volume poured (m^3)")
    w(f"variable tideal equal {_g(t_ideal)}     # the time the pour needs (s)")
    w(f"variable tmax   equal {_g(tmax)}     # a run that does not reach its end stops here")
    w(f"variable dump   equal {_g(case.dump)}     # dump interval (s)")
    w(f"variable thermo equal {case.thermo}")
    w(f"variable rsteps equal {case.restart}")
    w("")
    w("shell mkdir ${out}")
    w("log ${out}/log.lammps append")
    w("variable rexists equal is_file(${rfile})")
    w("if \"${resume} == yes && ${rexists} == 0\" then \"print 'ERROR: in.casting: -var resume yes, "
      "but the restart file ${rfile} is not there'\" \"quit 1\"")
    w("if \"${resume} == yes\" then \"jump SELF resume_read\"")
    w("units        si")
    w("atom_style   sph")
    w("atom_modify  map array")
    w("boundary     f f f")
    w("fix          nrm all property/atom d2_normal 3     # before read_data: it reads the Normals")
    w("read_data    ${case}/data.mould fix nrm NULL Normals")
    w("group        metal type 1")
    w("group        wall type 2")
    w("jump         SELF read_done")
    w("label        resume_read")
    w("read_restart ${rfile}")
    w("fix          nrm all property/atom d2_normal 3     # its values come from the restart file")
    w("label        read_done")
    w("include      ${case}/cavity.region            # the cavity, to the first wall layer")
    w("include      ${case}/casting.region           # the casting itself (fill %, speeds)")
    w("")
    w(f"pair_style   sphcast kernel {ns['kernel']} diffusion {ns['diffusion']}")
    w("pair_coeff   * * ${rho0} ${c0} ${mu} ${h}")
    w("neighbor     $(0.5*v_dx) multi")
    w("neigh_modify every 1 delay 0 check yes")
    w("neigh_modify binsize $(0.5*(2.0*v_h+0.5*v_dx))   # multi: the wall type has no cutoff of its own")
    w(f"fix          grav metal gravity ${{g}} vector {gx} {gy} {gz}")
    w(f"fix          int metal sphcast/integrate dt/cfl {_g(ns['cfl'])} {ns['reinit']}   # numerics: {case.numerics}")
    w("if \"${resume} == no\" then \"timestep $(0.1*v_h/v_c0)\"")
    w(f"fix          wallbc wall sphcast/wall metal model {ns['model']} normals normal {ns['guard']}")
    w("variable     guardn equal f_wallbc[1]")
    # the pour
    if case.rate_kind == "flow":
        rate = f"flow {_g(case.rate)}"
        w(f"# the pour: {_g(case.rate)} m^3/s")
    elif case.rate_kind == "velocity":
        rate = f"velocity {_g(case.rate)}"
        w(f"# the pour: {_g(case.rate)} m/s through the inlet")
    elif case.rate_kind == "head":
        w(f"# the pour: a falling head, Q sqrt(1 - hm/Hb), Q = {_g(case.rate)} m^3/s at the empty "
          f"casting, Hb = {_g(case.head)} m the basin's level above the casting's bottom, hm the "
          "metal's mean level in the casting (its fill fraction x its height)")
        w(f"variable     hfrac equal count(metal,casting)*${{dx}}^3/${{Vcast}}*{_g(geo.casting_height)}/{_g(case.head)}")
        w(f"variable     qhead equal {_g(case.rate)}*sqrt((1.0-v_hfrac)*(v_hfrac<1.0))")
        rate = "flow v_qhead"
    else:
        w(f"# the pour: the table {case.path.name} gives (t, Q), piecewise linear")
        w(f"variable     qtab equal {table_expression(case.table)}")
        rate = "flow v_qtab"
    until = (f"until/time {_g(case.stop_time)}" if case.stop_time else "until/volume ${Vpour}")
    w(f"fix          pour metal sphcast/inlet 1 dx ${{dx}} shape {shape} {rate} {until} "
      f"buffer {case.buffer}")
    w("")
    w("compute      fill metal sphcast/fill ${Vcav} region cavity wall wall vcrit ${vcrit} "
      "speed/region casting")
    w("variable     fill equal c_fill[1]")
    w("variable     massin equal c_fill[2]")
    w("variable     vsurf equal c_fill[3]")
    w("variable     fast equal c_fill[4]")
    w("variable     outside equal c_fill[5]")
    w("variable     cfill equal count(metal,casting)*${dx}^3/${Vcast}   # the casting's fill fraction")
    w("variable     fillmode string file")
    w("if \"${resume} == yes\" then \"variable fillmode delete\" \"variable fillmode string append\"")
    w("compute      rho metal property/atom rho   # dump custom has no rho of its own")
    dumpcols = "id type x y z vx vy vz c_rho c_fill[1]"
    if case.thermal:
        th = case.thermal
        w(f"# temperature and solid fraction: fix sphcast/thermal ({case.metal_name}: liquidus "
          f"{_g(me['liquidus'])} C, solidus {_g(me['solidus'])} C), mould at "
          f"{_g(th['mould_temperature'])} C, h = {_g(th['htc'])} W/m^2/K")
        w(f"fix          therm metal sphcast/thermal pour {_g(me['pour_temperature'])} "
          f"k {_g(me['conductivity'])} cp {_g(me['specific_heat'])} latent {_g(me['latent_heat'])} &")
        w(f"             liquidus {_g(me['liquidus'])} solidus {_g(me['solidus'])} wall wall "
          f"{_g(th['mould_temperature'])} {_g(th['htc'])} stop {_g(th['stop'])} viscosity kd 100 every 10")
        w("fix          thermout all print ${thermo} \"$(time:%.6f) $(f_therm[1]:%.3f) "
          "$(f_therm[2]:%.3f) $(f_therm[3]:%.3f) $(f_therm[4]:%.4f) $(f_therm[5]:%.5f) "
          "$(f_therm[6]) $(f_therm[7]:%.4g) $(f_therm[8]:%.4g)\" ${fillmode} ${out}/thermal.txt "
          "screen no title \"# time T_mean T_min T_max fs_max fs_mean n_stopped q_mould_W Q_mould_J\"")
        dumpcols += " f_therm[1] f_therm[2]"
    if case.probes:
        w("# pressure gauges ([probes]): p - pb, v, rho and the Shepard sum at each point, every "
          "${thermo} steps (compute sphcast/probe)")
        pts = " ".join(f"point {_g(p[0])} {_g(p[1])} {_g(p[2])}" for _, p in case.probes)
        w(f"compute      probe metal sphcast/probe {pts}")
        w("fix          probeout all ave/time ${thermo} 1 ${thermo} c_probe[*] mode vector "
          "${fillmode} ${out}/probes.txt title2 \"# step gauges\" "
          "title3 \"# gauge p vx vy vz rho shepard   (gauges: "
          + " ".join(n for n, _ in case.probes) + ")\"")
    w("")
    w("thermo_style custom step time dt atoms v_fill v_cfill v_massin v_vsurf v_fast v_outside "
      "f_pour[3] f_pour[5] v_guardn cpu")
    w("thermo_modify norm no lost warn flush yes format float %.6g")
    w("thermo       ${thermo}")
    w("fix          fillout all print ${thermo} \"$(time:%.6f) $(v_fill:%.6f) $(v_massin:%.6e) "
      "$(v_vsurf:%.4f) $(v_fast:%.4f) $(v_outside) $(f_pour[3]:%.6e) $(atoms) $(f_pour[5]:%.4f) "
      "$(v_guardn) $(f_pour[6]:%.6e) $(v_cfill:%.6f)\" ${fillmode} ${out}/fill.txt screen no "
      f"title \"# {FILL_COLUMNS}\"")
    w(f"dump         frames metal custom ${{thermo}} ${{out}}/metal.*.dump {dumpcols}")
    w("variable     dfirst string yes            # a resumed run: its first frame is on the schedule")
    w("if \"${resume} == yes\" then \"variable dfirst delete\" \"variable dfirst string no\"")
    w("dump_modify  frames every/time ${dump} first ${dfirst} sort id format float %.15g")
    w("restart      ${rsteps} ${out}/restart.a ${out}/restart.b")
    w("")
    w("if \"${nsteps} > 0\" then \"run ${nsteps}\" \"jump SELF the_end\"")
    if case.end_time is not None:
        w(f"# the end: t = {_g(case.end_time)} s")
        w(f"variable     tend equal {_g(case.end_time)}")
        w("print        \"sphcast fill: tend ${tend}\"")
        w("variable     stop equal time>=${tend}")
        w("fix          halt all halt ${thermo} v_stop > 0.5 error continue message no")
        w("run          100000000 upto")
    else:
        w(f"# the end: the casting {100 * case.end_full:g} % full (or t = tmax), then "
          f"{_g(case.after)} s more")
        w(f"variable     full equal {_g(case.end_full)}")
        w("print        \"sphcast fill: full ${full} tmax ${tmax}\"")
        w("variable     stop equal (v_cfill>=${full})||(time>=${tmax})")
        w("fix          halt all halt ${thermo} v_stop > 0.5 error continue message no")
        w("run          100000000 upto")
        w("unfix        halt")
        w("variable     stop delete")
        w(f"variable     tend equal $(time)+{_g(case.after)}")
        w("print        \"sphcast fill: full at $(time) s, tend ${tend}\"")
        w("variable     stop equal time>=${tend}")
        w("fix          halt all halt ${thermo} v_stop > 0.5 error continue message no")
        w("run          100000000 upto")
    w("write_dump   wall custom ${out}/wall.arrival id type x y z c_fill[3] modify sort id")
    w("write_restart ${out}/restart.end")
    w("print        \"sphcast casting: t = $(time) s, fill $(v_fill), casting $(v_cfill), outside "
      "$(v_outside), injected $(f_pour[3]) kg\"")
    w("label        the_end")
    p = out / "in.casting"
    p.write_text("\n".join(L) + "\n")
    return p


def opening_box(geo: Geometry) -> list:
    """The open inlet as a box ((lo, hi), m): its footprint (a disc's bounding square), from
    its plane to buffer + 2 layers outward. None for a normal off the axes."""
    import numpy as np

    case = geo.case
    n = np.asarray(case.normal)
    ax = int(np.argmax(np.abs(n)))
    if abs(n[ax]) < 1.0 - 1e-9:
        return []
    c = np.asarray(case.centre, float)
    half = np.zeros(3)
    t = [k for k in range(3) if k != ax]
    sz = case.size if case.shape == "rectangle" else (case.size[0], case.size[0])
    half[t[0]], half[t[1]] = sz[0] / 2, sz[1] / 2
    lo, hi = c - half, c + half
    reach = -n[ax] * (case.buffer + 2) * case.dx       # outward
    if reach > 0:
        hi[ax] = c[ax] + reach
    else:
        lo[ax] = c[ax] + reach
    # the region's pad grows every box by dx/2: keep the opening's footprint its own
    g = 0.5 * case.dx
    lo[t] += g
    hi[t] -= g
    return [(lo, hi)]


def write_mould_files(geo: Geometry, out: Path) -> None:
    """data.mould, cavity.region and casting.region in ``out``."""
    from .mould import REGION_PAD_DEFAULT, write_box_region, write_data

    write_data(out / "data.mould", geo.mould, rho0=geo.case.metal["density"],
               source=geo.case.stl.name)
    m = geo.mould
    extra = opening_box(geo)
    write_box_region(out / "cavity.region", m.boxes + extra, m.dx, "cavity", REGION_PAD_DEFAULT,
                     f"# the cavity as {len(m.boxes)} boxes of dx = {m.dx:.9g} cells ({m.n_capacity} "
                     f"cells), each grown by {REGION_PAD_DEFAULT:g} dx (to the first wall layer)"
                     + ("\n# and the open inlet: its footprint up to buffer + 2 layers outside "
                        "(metal standing in the opening has not left the mould)" if extra else ""))
    boxes = geo.casting_boxes()
    write_box_region(out / "casting.region", boxes, geo.dx, "casting", 0.0,
                     f"# the casting: {int(geo.casting_site.sum())} cells of dx = {geo.dx:.9g} "
                     f"as {len(boxes)} boxes (volume {geo.casting_volume:.9g})")
