/* ----------------------------------------------------------------------
   sphcast: registers every sphcast style with LAMMPS (plugin load, or LAMMPS_PLUGIN_PATH)
------------------------------------------------------------------------- */

#include "sphcast_lammpsplugin.h"

#include "lammps.h"

#include "compute_sphcast_fill.h"
#include "compute_sphcast_probe.h"
#include "fix_sphcast_inlet.h"
#include "fix_sphcast_integrate.h"
#include "fix_sphcast_surface.h"
#include "fix_sphcast_thermal.h"
#include "fix_sphcast_wall.h"
#include "pair_sphcast.h"

using namespace LAMMPS_NS;

static Pair *pair_sphcast_creator(LAMMPS *lmp)
{
  return new PairSPHCast(lmp);
}

static Fix *fix_sphcast_integrate_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPHCastIntegrate(lmp, argc, argv);
}

static Fix *fix_sphcast_inlet_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPHCastInlet(lmp, argc, argv);
}

static Fix *fix_sphcast_wall_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPHCastWall(lmp, argc, argv);
}

static Fix *fix_sphcast_surface_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPHCastSurface(lmp, argc, argv);
}

static Fix *fix_sphcast_thermal_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPHCastThermal(lmp, argc, argv);
}

static Compute *compute_sphcast_fill_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeSPHCastFill(lmp, argc, argv);
}

static Compute *compute_sphcast_probe_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeSPHCastProbe(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  // the plugin is built against this LAMMPS series' headers (CMake checks 2025.7.22)
  const char *version = ((LAMMPS *) lmp)->version;
  lammpsplugin_t plugin;

  plugin.version = version;
  plugin.style = "pair";
  plugin.name = "sphcast";
  plugin.info = "sphcast: weakly compressible SPH fluid (Tait EOS, laminar viscosity)";
  plugin.author = "sphcast developers";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_sphcast_creator;
  plugin.handle = handle;
  (*reg)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "sphcast/integrate";
  plugin.info = "sphcast: leap-frog integration with CFL-adaptive time step";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_sphcast_integrate_creator;
  (*reg)(&plugin, lmp);

  plugin.name = "sphcast/wall";
  plugin.info = "sphcast: dummy-particle wall with CSPM pressure (paper or Adami model)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_sphcast_wall_creator;
  (*reg)(&plugin, lmp);

  plugin.name = "sphcast/inlet";
  plugin.info = "sphcast: inlet patch injecting particles at a velocity or flow rate";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_sphcast_inlet_creator;
  (*reg)(&plugin, lmp);

  plugin.name = "sphcast/surface";
  plugin.info = "sphcast: surface tension of a free surface (CSF, sigma per type)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_sphcast_surface_creator;
  (*reg)(&plugin, lmp);

  plugin.name = "sphcast/thermal";
  plugin.info = "sphcast: temperature, conduction, mould heat loss, latent heat, solid fraction";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_sphcast_thermal_creator;
  (*reg)(&plugin, lmp);

  plugin.style = "compute";
  plugin.name = "sphcast/fill";
  plugin.info = "sphcast: casting fill metrics (fill fraction, free surface, first arrival)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_sphcast_fill_creator;
  (*reg)(&plugin, lmp);

  plugin.name = "sphcast/probe";
  plugin.info = "sphcast: pressure, velocity and free-surface gauges by kernel interpolation";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_sphcast_probe_creator;
  (*reg)(&plugin, lmp);
}
