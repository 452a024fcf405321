/* ----------------------------------------------------------------------
   sphcast: fix sphcast/integrate

   Leap-frog in kick-drift-kick form (Song et al. 2019, eqs. 4-5; docs/model.md, time integration):
     v(t+dt/2)   = v(t)   + dt/2 a(t)             rho(t+dt/2) = rho(t) + dt/2 drho(t)
     x(t+dt)     = x(t)   + dt v(t+dt/2)
     forces at t+dt with the predictors   vest = v(t) + dt a(t),  rho* = rho(t) + dt drho(t)
     v(t+dt)     = v(t+dt/2)   + dt/2 a(t+dt)     rho(t+dt) = rho(t+dt/2) + dt/2 drho(t+dt)
   With dt/cfl the step is set after every step from
     dt = min( C h/(c0 + |v|),  Cf sqrt(h/|a|),  Cv rho h^2/mu )   over the group,
   clamped by dt/max; below dt/min the run stops naming the particle and the limit.
------------------------------------------------------------------------- */

#include "fix_sphcast_integrate.h"

#include "pair_sphcast.h"

#include "sphcast_group.h"
#include "sphcast_kernels.h"
#include "sphcast_parse.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "output.h"
#include "pair.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace FixConst;

static const char *const LIMIT_NAME[3] = {"CFL (acoustic) limit C h/(c0+|v|)",
                                          "force limit Cf sqrt(h/|a|)",
                                          "viscous limit Cv rho h^2/mu"};

/* ---------------------------------------------------------------------- */

FixSPHCastIntegrate::FixSPHCastIntegrate(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), rho_half(nullptr), rho_star(nullptr), have_state(0), comm_rho(0),
    adaptive(0), c_cfl(0.25), c_force(0.25),
    c_visc(0.125), dt_max(std::numeric_limits<double>::max()), dt_min(0.0), rho0(nullptr),
    c0(nullptr), mu(nullptr), h(0.0), shift_on(0), shift_A(0.0), shift_dx(0.0),
    shift_surface(0.0), shift_dx_pending(0), pair(nullptr), reinit_on(0), reinit_theta(0.0), reinit_eps(0.15), reinit_floor(1.0), reinit_every(1), reinit_surface(0), reinit_shepard(0), reinit_lattice(1), reinit_lat(nullptr), reinit_lat_pending(0),
    nmax_sum(0), rsum(nullptr), vec_step(-1)
{
  time_integrate = 1;
  vector_flag = 1;
  size_vector = 4;
  global_freq = 1;
  extvector = 0;
  comm_forward = 4;
  comm_reverse = 6;
  restart_global = 1;
  restart_peratom = 1;

  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key != "dt/cfl" && key != "dt/force" && key != "dt/visc" && key != "dt/max" &&
        key != "dt/min" && key != "shift" && key != "reinit" && key != "reinit/centroid" &&
        key != "reinit/floor" && key != "reinit/every" && key != "reinit/surface" &&
        key != "reinit/target" && key != "reinit/lattice")
      error->all(FLERR, "Fix sphcast/integrate: unknown keyword {}", key);
    if (iarg + 1 >= narg)
      error->all(FLERR, "Fix sphcast/integrate: keyword {} needs a value", key);
    const char *val = arg[iarg + 1];
    if (key == "reinit/target") {
      if (strcmp(val, "kernel") == 0)
        reinit_shepard = 0;
      else if (strcmp(val, "shepard") == 0)
        reinit_shepard = 1;
      else if (strcmp(val, "complete") == 0)
        reinit_shepard = 2;
      else
        error->all(FLERR,
                   "Fix sphcast/integrate: reinit/target {} must be kernel, shepard or complete",
                   val);
      iarg += 2;
      continue;
    }
    if (key == "reinit/lattice" || key == "reinit/surface") {
      (key == "reinit/lattice" ? reinit_lattice : reinit_surface) =
          sphcast::parse_yes_no(error, "Fix sphcast/integrate", key, val);
      iarg += 2;
      continue;
    }
    const double x = sphcast::parse_number(error, "Fix sphcast/integrate", key, val);
    if (key == "dt/cfl") {
      adaptive = 1;
      c_cfl = x;
      if (!(x > 0.0 && x <= 1.0))
        error->all(FLERR, "Fix sphcast/integrate: dt/cfl {} must be in (0,1]", val);
    } else if (key == "dt/force") {
      c_force = x;
      if (!(x > 0.0 && x <= 1.0))
        error->all(FLERR, "Fix sphcast/integrate: dt/force {} must be in (0,1]", val);
    } else if (key == "dt/visc") {
      c_visc = x;
      if (!(x > 0.0 && x <= 1.0))
        error->all(FLERR, "Fix sphcast/integrate: dt/visc {} must be in (0,1]", val);
    } else if (key == "shift") {
      shift_on = 1;
      shift_A = x;
      if (!(x > 0.0)) error->all(FLERR, "Fix sphcast/integrate: shift {} must be > 0", val);
    } else if (key == "reinit") {
      reinit_on = 1;
      reinit_theta = x;
      if (!(x > 0.0 && x <= 1.0))
        error->all(FLERR, "Fix sphcast/integrate: reinit {} must be in (0,1]", val);
    } else if (key == "reinit/centroid") {
      reinit_eps = x;
      if (!(x > 0.0 && x < 1.0))
        error->all(FLERR, "Fix sphcast/integrate: reinit/centroid {} must be in (0,1)", val);
    } else if (key == "reinit/floor") {
      reinit_floor = x;
      if (!(x >= 0.5 && x <= 1.0))
        error->all(FLERR, "Fix sphcast/integrate: reinit/floor {} must be in [0.5,1]", val);
    } else if (key == "reinit/every") {
      if (!(x >= 1.0 && x <= 1.0e6 && x == std::floor(x)))
        error->all(FLERR, "Fix sphcast/integrate: reinit/every {} must be a whole number >= 1",
                   val);
      reinit_every = (int) x;
    } else if (key == "dt/max") {
      dt_max = x;
      if (!(x > 0.0)) error->all(FLERR, "Fix sphcast/integrate: dt/max {} must be > 0", val);
    } else if (key == "dt/min") {
      dt_min = x;
      if (!(x >= 0.0)) error->all(FLERR, "Fix sphcast/integrate: dt/min {} must be >= 0", val);
    } else {
      error->all(FLERR, "Fix sphcast/integrate: unknown keyword {}", key);
    }
    iarg += 2;
  }
  if (dt_min >= dt_max)
    error->all(FLERR, "Fix sphcast/integrate: dt/min {} must be below dt/max {}", dt_min, dt_max);
  for (int k = 3; k < narg; k += 2)
    if ((strcmp(arg[k], "reinit/centroid") == 0 || strcmp(arg[k], "reinit/floor") == 0 ||
         strcmp(arg[k], "reinit/every") == 0 || strcmp(arg[k], "reinit/surface") == 0 ||
         strcmp(arg[k], "reinit/target") == 0 || strcmp(arg[k], "reinit/lattice") == 0) &&
        !reinit_on)
      error->all(FLERR, "Fix sphcast/integrate: {} needs reinit", arg[k]);
  if (!adaptive) {
    for (int k = 3; k < narg; k += 2)
      if (strcmp(arg[k], "dt/min") == 0 || strcmp(arg[k], "dt/max") == 0 ||
          strcmp(arg[k], "dt/force") == 0 || strcmp(arg[k], "dt/visc") == 0)
        error->all(FLERR, "Fix sphcast/integrate: {} needs dt/cfl", arg[k]);
  }

  if (!atom->rho_flag || !atom->vest_flag)
    error->all(FLERR, "Fix sphcast/integrate requires atom_style sph (rho, drho, vest)");

  if (adaptive) nevery = 1;
  vec[0] = vec[1] = vec[2] = 0.0;

  grow_arrays(atom->nmax);
  create_attribute = 1;    // atoms created later get "no force-time density yet" (set_arrays)
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) rho_half[i] = rho_star[i] = atom->rho[i];
}

/* ---------------------------------------------------------------------- */

FixSPHCastIntegrate::~FixSPHCastIntegrate()
{
  if (modify->get_fix_by_id(id)) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
  }
  memory->destroy(rho_half);
  memory->destroy(rho_star);
  memory->destroy(rsum);
  delete[] reinit_lat;
}

/* ---------------------------------------------------------------------- */

int FixSPHCastIntegrate::setmask()
{
  int mask = 0;
  mask |= INITIAL_INTEGRATE;
  mask |= FINAL_INTEGRATE;
  mask |= PRE_FORCE;    // setup_pre_force(); pre_force() finds a pending shifting spacing
  if (adaptive) mask |= END_OF_STEP;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixSPHCastIntegrate::init()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt;

  pair = dynamic_cast<PairSPHCast *>(force->pair_match("^sphcast", 0));
  if (!pair) error->all(FLERR, "Fix sphcast/integrate requires pair_style sphcast");
  const PairSPHCast::Model model = pair->model();
  rho0 = model.rho0;
  c0 = model.c0;
  mu = model.mu;
  h = model.h;

  if (shift_on) {
    // particle spacing from the particle volume m / rho0, averaged over the group; a group
    // that is empty now (filled by an inlet) gets it at the first step with particles
    shift_dx = 0.5 * h;
    shift_dx_pending = 1;
    find_shift_dx();
    shift_surface = domain->dimension == 3 ? 2.4 : 1.5;    // div r below this: free surface
  }

  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix sphcast/integrate does not support run_style respa");

  if (reinit_on) reinit_lattice_sums();
}

/* ----------------------------------------------------------------------
   reinit/lattice: the kernel sum S of a particle on a simple cubic lattice at rest at rho0
   is not rho0 but rho0 a^dim sum_n W(|n| a) (3D cubic spline, h = 1.2 dx: 1.00081 rho0;
   2D: 0.99976 rho0). The inlet and sphcast mould make particles on that lattice at rho0,
   where rho - S (invariant) is then -0.0008 rho0: relaxing rho to S would compress a fluid
   at rest by that much. Per type, a = (m / rho0)^(1/dim); with per-atom masses, one a for
   the group, the mean of (m / rho0)^(1/dim) over it (found at the first reinit step on which
   the group has particles).
------------------------------------------------------------------------- */

void FixSPHCastIntegrate::reinit_lattice_sums()
{
  const int ntypes = atom->ntypes;
  const int dim = domain->dimension;
  delete[] reinit_lat;
  reinit_lat = new double[ntypes + 1];
  for (int t = 0; t <= ntypes; t++) reinit_lat[t] = 1.0;
  reinit_lat_pending = 0;
  if (!reinit_lattice) return;
  auto *sp = dynamic_cast<PairSPHCast *>(pair);
  if (!sp) return;
  if (!atom->rmass) {
    for (int t = 1; t <= ntypes; t++)
      if (atom->mass_setflag && atom->mass_setflag[t] && rho0[t] > 0.0) {
        const double a = std::pow(atom->mass[t] / rho0[t], 1.0 / dim);
        reinit_lat[t] = std::pow(a, dim) * sp->lattice_sum(a);
      }
    return;
  }
  const double a = sphcast::mean_spacing(atom, groupbit, rho0, dim, world, -1.0);
  if (a <= 0.0) {
    reinit_lat_pending = 1;
    return;
  }
  const double lat = std::pow(a, dim) * sp->lattice_sum(a);
  for (int t = 1; t <= ntypes; t++) reinit_lat[t] = lat;
}

/* ----------------------------------------------------------------------
   before the setup forces: velocities given by the deck are the force-time velocities
------------------------------------------------------------------------- */

void FixSPHCastIntegrate::find_shift_dx()
{
  const double a = sphcast::mean_spacing(atom, groupbit, rho0, domain->dimension, world, -1.0);
  if (a > 0.0) {
    shift_dx = a;
    shift_dx_pending = 0;
  }
}

// before the forces of every step: the shifting spacing of a group that was empty at init,
// once it has particles (the pair style reads it in its compute)
void FixSPHCastIntegrate::pre_force(int)
{
  if (shift_dx_pending) find_shift_dx();
}

void FixSPHCastIntegrate::setup_pre_force(int)
{
  if (shift_dx_pending) find_shift_dx();
  double **v = atom->v;
  double **vest = atom->vest;
  double *rho = atom->rho;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  if (!have_state) {
    // first run: the deck's velocities are the force-time velocities
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        vest[i][0] = v[i][0];
        vest[i][1] = v[i][1];
        vest[i][2] = v[i][2];
      }
    comm_rho = 0;
    comm->forward_comm(this, 3);
  } else {
    // a continued run (or a restart): recompute the very forces of the last step, with the
    // predictors vest and rho* they were computed with, so that the run continues exactly
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) {
        rho_half[i] = rho[i];    // the synchronised density, put back in setup()
        if (!std::isnan(rho_star[i])) rho[i] = rho_star[i];    // NaN: created since (set_arrays)
      }
    comm_rho = 1;
    comm->forward_comm(this, 4);
  }
}

void FixSPHCastIntegrate::setup(int)
{
  if (have_state) {
    double *rho = atom->rho;
    const int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++)
      if (mask[i] & groupbit) rho[i] = rho_half[i];
    comm_rho = 1;
    comm->forward_comm(this, 4);
  }
  if (adaptive) end_of_step();
}

/* ---------------------------------------------------------------------- */

void FixSPHCastIntegrate::initial_integrate(int)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **vest = atom->vest;
  double *rho = atom->rho;
  const double *drho = atom->drho;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) {
      // not integrated: its force-time density is its density (so an atom that joins the
      // group later, e.g. by a group command between runs, continues from a valid one)
      rho_star[i] = rho[i];
      continue;
    }
    const double dtfm = dtf / (rmass ? rmass[i] : mass[type[i]]);
    v[i][0] += dtfm * f[i][0];
    v[i][1] += dtfm * f[i][1];
    v[i][2] += dtfm * f[i][2];
    vest[i][0] = v[i][0] + dtfm * f[i][0];
    vest[i][1] = v[i][1] + dtfm * f[i][1];
    vest[i][2] = v[i][2] + dtfm * f[i][2];
    rho_half[i] = rho[i] + dtf * drho[i];
    rho[i] = rho_star[i] = rho_half[i] + dtf * drho[i];
    x[i][0] += dtv * v[i][0];
    x[i][1] += dtv * v[i][1];
    x[i][2] += dtv * v[i][2];
  }
}

/* ---------------------------------------------------------------------- */

void FixSPHCastIntegrate::final_integrate()
{
  double **v = atom->v;
  double **f = atom->f;
  double *rho = atom->rho;
  const double *drho = atom->drho;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dtfm = dtf / (rmass ? rmass[i] : mass[type[i]]);
    v[i][0] += dtfm * f[i][0];
    v[i][1] += dtfm * f[i][1];
    v[i][2] += dtfm * f[i][2];
    rho[i] = rho_half[i] + dtf * drho[i];
  }
  have_state = 1;
  // every reinit/every steps (counted on the step number, so restarts and any rank count
  // agree), with the rate of that many steps: 1 - (1 - THETA)^every
  if (reinit_on && update->ntimestep % reinit_every == 0) reinit_density();
  if (shift_on) shift_positions();
}

/* ----------------------------------------------------------------------
   Interior density re-initialisation (opt-in keyword reinit THETA; with reinit/every N only
   on steps that are multiples of N, with THETA_N = 1 - (1 - THETA)^N):
     S_i = m_i W(0) + sum_j m_j W_ij       (fluid and wall neighbours within 2h)
     c_i = | sum_j W_ij (x_j - x_i) | / ( h sum_j W_ij )
     rho_i <- rho_i + THETA (max(S_i, F rho0) - rho_i)
                                where c_i < reinit/centroid (default 0.15), F = reinit/floor
     rho_i <- rho_i + THETA (F rho0 - rho_i)
                                elsewhere (the surface, and a particle with no neighbour),
                                where rho_i < F rho0, with reinit/surface yes
   The continuity form sum_j m_j v_ij . grad W_ij is the time derivative of S_i, so
   rho_i - S_i never changes along a particle's path: a particle made at rho0 with part of
   its kernel empty (an inlet layer, the free surface of the initial fluid, a stretched
   stream) keeps that excess and, once surrounded, holds its neighbours at more than the
   lattice spacing (a foam). Where the kernel is complete (c_i small: the neighbours are
   spread evenly round the particle) the kernel sum is the particle's density, and the
   excess is relaxed away at the rate THETA per step. Free-surface particles (c_i large) are
   not relaxed towards S (which would put the surface under tension). With reinit/surface yes
   they are kept from falling below F rho0 instead: by the same invariant, a particle that
   leaves the fluid or slides off a wall loses the kernel sum of the neighbours it left, and
   a lone drop ends far below rho0, at a large tension that no physics here gives it (a free
   surface is at the ambient pressure).
   reinit/target complete: the Shepard mean with the kernel's empty part filled at rho0,
     G_i = min(1, (m_i W(0) / rho_i + sum_j (m_j / rho_j) W_ij) / L)   (L: the lattice's)
     rho_i <- rho_i + max(THETA, 1 - G_i) (max(G_i <rho>_i + (1 - G_i) rho0, F rho0) - rho_i)
   for every particle: a lone drop (G ~ 0.3) goes to rho0 at once, a complete kernel is
   the Shepard filter.
------------------------------------------------------------------------- */

void FixSPHCastIntegrate::reinit_density()
{
  if (atom->nmax > nmax_sum) {
    nmax_sum = atom->nmax;
    memory->destroy(rsum);
    memory->create(rsum, nmax_sum, 6, "sphcast/integrate:rsum");
  }
  // only the integrated particles' sums are accumulated (owned and, with newton, ghost)
  const int nall = atom->nlocal + atom->nghost;
  const int *gmask = atom->mask;
  for (int i = 0; i < nall; i++)
    if (gmask[i] & groupbit)
      for (int k = 0; k < 6; k++) rsum[i][k] = 0.0;
  // the sums over the pair style's list, from the positions it packed for this step's forces
  // (pass 1 of its force loop, then the sums); W(0) is the particle's own term
  auto *sp = dynamic_cast<PairSPHCast *>(pair);
  if (!sp || sp->packed_step != update->ntimestep)
    error->all(FLERR, "Fix sphcast/integrate: reinit needs pair sphcast's forces of step {} "
                      "(is 'pair_modify compute no' set?)", update->ntimestep);
  const double w0 = sp->reinit_sums(rsum, groupbit, reinit_shepard != 0);
  if (reinit_lat_pending) reinit_lattice_sums();
  if (force->newton_pair) comm->reverse_comm(this);

  double *rho = atom->rho;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double ih = 1.0 / h;
  const double theta =
      reinit_every == 1 ? reinit_theta : 1.0 - std::pow(1.0 - reinit_theta, reinit_every);
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double *s = rsum[i];
    const bool interior =
        s[1] > 0.0 && std::sqrt(s[2] * s[2] + s[3] * s[3] + s[4] * s[4]) * ih / s[1] < reinit_eps;
    const double mi = rmass ? rmass[i] : mass[type[i]];
    if (reinit_shepard) {
      // the Shepard mean of the densities around the particle, itself included: its
      // neighbours' force-time densities (those the pair style packed), its own of now
      const double vol = mi * w0 / rho[i] + s[5];    // the kernel's filled volume Gamma_i
      const double shep = (mi * w0 + s[0]) / vol;
      if (reinit_shepard == 2) {
        const double G = std::min(1.0, vol / reinit_lat[type[i]]);
        const double target =
            std::max(G * shep + (1.0 - G) * rho0[type[i]], reinit_floor * rho0[type[i]]);
        const double th = std::max(theta, 1.0 - G);
        rho[i] += th * (target - rho[i]);
        continue;
      }
      const double target = std::max(shep, reinit_floor * rho0[type[i]]);
      if (interior || reinit_surface) rho[i] += theta * (target - rho[i]);
      continue;
    }
    if (!interior) {
      if (reinit_surface) {
        const double target = reinit_floor * rho0[type[i]];
        if (rho[i] < target) rho[i] += theta * (target - rho[i]);
      }
      continue;
    }
    const double S = (mi * w0 + s[0]) / reinit_lat[type[i]];
    const double target = std::max(S, reinit_floor * rho0[type[i]]);
    if (target < rho[i] || S > rho[i]) rho[i] += theta * (target - rho[i]);
  }
}

/* ----------------------------------------------------------------------
   Fickian particle shifting (Lind et al. 2012; Skillen et al. 2013):
     dr_i = - A h |v_i| dt grad C_i,   |dr_i| <= 0.1 h
   Near a free surface (div r < 1.5 in 2D, 2.4 in 3D) only the part tangential to the
   surface (normal along grad C) is kept, so the surface does not diffuse.
------------------------------------------------------------------------- */

void FixSPHCastIntegrate::shift_positions()
{
  double **gc = pair->gradc;
  if (!gc) return;
  double **x = atom->x;
  double **v = atom->v;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dmax = 0.1 * h;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double vv = std::sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    const double D = shift_A * h * vv * dtv;
    double d[3] = {-D * gc[i][0], -D * gc[i][1], -D * gc[i][2]};
    if (gc[i][3] < shift_surface) {
      const double g2 = gc[i][0] * gc[i][0] + gc[i][1] * gc[i][1] + gc[i][2] * gc[i][2];
      if (g2 > 0.0) {
        const double dn = (d[0] * gc[i][0] + d[1] * gc[i][1] + d[2] * gc[i][2]) / g2;
        for (int k = 0; k < 3; k++) d[k] -= dn * gc[i][k];
      }
    }
    const double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double s = dl > dmax ? dmax / dl : 1.0;
    x[i][0] += s * d[0];
    x[i][1] += s * d[1];
    x[i][2] += s * d[2];
  }
}

void *FixSPHCastIntegrate::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "shift/on") == 0) return (void *) &shift_on;
  if (strcmp(str, "shift/dx") == 0) return (void *) &shift_dx;
  // per atom: a fix that creates atoms between the two half steps sets them (fix sphcast/inlet)
  if (strcmp(str, "rho_half") == 0) {
    dim = 1;
    return (void *) rho_half;
  }
  if (strcmp(str, "rho_star") == 0) {
    dim = 1;
    return (void *) rho_star;
  }
  return nullptr;
}

/* ----------------------------------------------------------------------
   smallest admissible step over the group; stops the run below dt/min
------------------------------------------------------------------------- */

double FixSPHCastIntegrate::adaptive_dt()
{
  double **v = atom->v;
  double **f = atom->f;
  const double *rho = atom->rho;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;

  double best = std::numeric_limits<double>::max();
  int which = 0;
  tagint who = 0;
  double whorho = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const int t = type[i];
    const double vv = std::sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    const double m = rmass ? rmass[i] : mass[t];
    const double a = std::sqrt(f[i][0] * f[i][0] + f[i][1] * f[i][1] + f[i][2] * f[i][2]) / m;
    double lim[3];
    lim[0] = c_cfl * h / (c0[t] + vv);
    lim[1] = a > 0.0 ? c_force * std::sqrt(h / a) : std::numeric_limits<double>::max();
    lim[2] = mu[t] > 0.0 ? c_visc * rho[i] * h * h / mu[t] : std::numeric_limits<double>::max();
    for (int k = 0; k < 3; k++)
      if (lim[k] < best) {
        best = lim[k];
        which = k;
        who = tag[i];
        whorho = rho[i];
      }
  }

  struct {
    double value;
    int rank;
  } in{best, comm->me}, out{0.0, 0};
  MPI_Allreduce(&in, &out, 1, MPI_DOUBLE_INT, MPI_MINLOC, world);
  if (out.value < dt_min) {
    double info[3] = {(double) who, (double) which, whorho};
    MPI_Bcast(info, 3, MPI_DOUBLE, out.rank, world);
    if (info[2] <= 0.0)    // the viscous limit of a negative density: say what happened
      error->all(FLERR,
                 "Fix sphcast/integrate: atom {} has density {:.6g} at step {}: the run has "
                 "become unstable; use a smaller time step (dt/cfl), and for drops and a free "
                 "surface under tension see reinit ... reinit/surface yes",
                 (tagint) info[0], info[2], update->ntimestep);
    error->all(FLERR,
               "Fix sphcast/integrate: time step {:.6g} below dt/min {:.6g} at step {}: particle "
               "{} set it by the {}",
               out.value, dt_min, update->ntimestep, (tagint) info[0], LIMIT_NAME[(int) info[1]]);
  }
  if (out.value == std::numeric_limits<double>::max()) return update->dt;    // empty group
  return std::min(out.value, dt_max);
}

/* ---------------------------------------------------------------------- */

void FixSPHCastIntegrate::end_of_step()
{
  vec_step = -1;    // the thermo vector is recomputed after this step's changes
  const double dt = adaptive_dt();
  if (dt == update->dt) return;
  update->update_time();    // keep update->atime right across the change
  update->dt = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
  output->reset_dt();
}

void FixSPHCastIntegrate::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt;
}

/* ----------------------------------------------------------------------
   thermo vector: dt, max |v|, max |rho/rho0 - 1| over the group
------------------------------------------------------------------------- */

void FixSPHCastIntegrate::update_vector()
{
  if (vec_step == update->ntimestep) return;
  vec_step = update->ntimestep;
  double **v = atom->v;
  const double *rho = atom->rho;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  double loc[2] = {0.0, 0.0};
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double vv = v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2];
    loc[0] = std::max(loc[0], vv);
    loc[1] = std::max(loc[1], std::fabs(rho[i] / rho0[type[i]] - 1.0));
  }
  double glob[2];
  MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_MAX, world);
  vec[0] = update->dt;
  vec[1] = std::sqrt(glob[0]);
  vec[2] = glob[1];
  vec[3] = shift_on ? shift_dx : 0.0;
}

double FixSPHCastIntegrate::compute_vector(int n)
{
  if (!rho0) return 0.0;
  update_vector();
  return vec[n];
}

/* ----------------------------------------------------------------------
   per-atom rho_half migrates with its atom
------------------------------------------------------------------------- */

void FixSPHCastIntegrate::grow_arrays(int nmax)
{
  memory->grow(rho_half, nmax, "sphcast/integrate:rho_half");
  memory->grow(rho_star, nmax, "sphcast/integrate:rho_star");
}

/* an atom created after this fix (create_atoms, lammps_create_atoms): no step of it yet, so
   no force-time density; NaN marks that, and a continued run's setup keeps its rho */

void FixSPHCastIntegrate::set_arrays(int i)
{
  rho_half[i] = rho_star[i] = std::numeric_limits<double>::quiet_NaN();
}

void FixSPHCastIntegrate::copy_arrays(int i, int j, int)
{
  rho_half[j] = rho_half[i];
  rho_star[j] = rho_star[i];
}

int FixSPHCastIntegrate::pack_exchange(int i, double *buf)
{
  buf[0] = rho_half[i];
  buf[1] = rho_star[i];
  return 2;
}

int FixSPHCastIntegrate::unpack_exchange(int nlocal, double *buf)
{
  rho_half[nlocal] = buf[0];
  rho_star[nlocal] = buf[1];
  return 2;
}

/* ----------------------------------------------------------------------
   restart: the flag that a step was taken (global) and rho* (per atom); vest is part of
   atom_style sph's own restart data
------------------------------------------------------------------------- */

void FixSPHCastIntegrate::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[1] = {(double) have_state};
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 1, fp);
  }
}

void FixSPHCastIntegrate::restart(char *buf)
{
  auto *list = (double *) buf;
  have_state = (int) list[0];
}

int FixSPHCastIntegrate::pack_restart(int i, double *buf)
{
  buf[0] = 2;
  buf[1] = rho_star[i];
  return 2;
}

void FixSPHCastIntegrate::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  rho_star[nlocal] = extra[nlocal][m];
}

/* ---------------------------------------------------------------------- */

int FixSPHCastIntegrate::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  double **vest = atom->vest;
  const double *rho = atom->rho;
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list[k];
    buf[m++] = vest[j][0];
    buf[m++] = vest[j][1];
    buf[m++] = vest[j][2];
    if (comm_rho) buf[m++] = rho[j];
  }
  return m;
}

void FixSPHCastIntegrate::unpack_forward_comm(int n, int first, double *buf)
{
  double **vest = atom->vest;
  double *rho = atom->rho;
  int m = 0;
  for (int i = first; i < first + n; i++) {
    vest[i][0] = buf[m++];
    vest[i][1] = buf[m++];
    vest[i][2] = buf[m++];
    if (comm_rho) rho[i] = buf[m++];
  }
}

int FixSPHCastIntegrate::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  const int *mask = atom->mask;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) buf[m++] = (mask[i] & groupbit) ? rsum[i][k] : 0.0;
  return m;
}

void FixSPHCastIntegrate::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 6; k++) rsum[list[i]][k] += buf[m++];
}

double FixSPHCastIntegrate::memory_usage()
{
  return 2.0 * atom->nmax * sizeof(double) + 6.0 * nmax_sum * sizeof(double);
}
