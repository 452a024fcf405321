/* ----------------------------------------------------------------------
   sphcast: fix sphcast/inlet

   Injects particles of one type through a patch (rectangle or disc) in a plane, e.g. the
   top of a sprue. The patch carries a square lattice of N points, spacing dx, around its
   centre: a rectangle's n = floor(side/dx) points per side are centred, at the offsets
   (i - (n - 1)/2) dx, i = 0..n-1; a disc's are the points ((i + 1/2) dx, (j + 1/2) dx)
   inside its circle. One layer of N particles enters per
     T = N dx^3 / Q        (flow Q)        or        T = dx / V        (velocity V),
   with the velocity V = Q / (N dx^2) along the inflow normal n. Layer k (k = 1, 2, ...) is
   due at t_k = t0 + k T and enters at the patch plane; a layer created later, at step time
   t > t_k, is placed at C + n V (t - t_k), where it would have been had it entered at t_k.
   So the layers are exactly dx apart along n and the injected volume is N dx^3 floor(Q t/
   (N dx^3)): Q t within one layer, the mass exactly count * m. The schedule is kept as the
   distance travelled, S(t) = V (t - t0) (layer k due at S = k dx, placed S - k dx downstream),
   so that a rate from an equal-style variable (v_NAME, re-evaluated every step) runs on the
   same code: S then grows by V dt with each step's V.

   With `buffer N` the next N layers exist ahead of schedule upstream of the patch (group
   ID_buffer, moved at V, not integrated) and join the fix group as they cross the patch
   plane, so that an entering particle has a full kernel: the continuity density is the
   summation density plus an offset fixed when the particle is made, and a particle made
   at rho0 with half a kernel would keep +0.3 rho0 for good (the metal would foam).

   The particles are created with the library call lammps_create_atoms() (atom_vec.h is not
   among the installed headers), from pre_exchange() on a step the fix has asked LAMMPS to
   re-neighbour (next_reneighbor, set one step ahead in end_of_step()), like fix deposit.
   The call is collective: every rank passes the same list and keeps the atoms inside its
   subdomain; LAMMPS assigns new unique IDs and updates natoms and the atom map.
------------------------------------------------------------------------- */

#include "fix_sphcast_inlet.h"

#include "fix_sphcast_integrate.h"
#include "pair_sphcast.h"
#include "sphcast_parse.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "input.h"
#include "library.h"
#include "modify.h"
#include "pair.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace FixConst;

enum { SHAPE_RECT = 0, SHAPE_DISC = 1 };

static constexpr double LAYER_TOL = 1.0e-9;    // relative tolerance of the layer schedule
static constexpr double MAX_PATCH_SITES = 1.0e7;    // lattice sites of one patch, at most

/* ---------------------------------------------------------------------- */

FixSPHCastInlet::FixSPHCastInlet(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), itype(0), dx(0.0), shape(SHAPE_RECT), size1(0.0), size2(0.0),
    flow_mode(0), vel(0.0), flow(0.0), ivar(-1), s_ref(0.0), t_ref(0.0), t_end(0.0),
    until_volume(-1.0), until_time(-1.0), rho_in(-1.0),
    rho_given(0), max_layers(-1), t0(0.0), layers_done(0), ninjected(0),
    mass_injected(0.0), warned_lost(0), held(0.0), nheld(0), warned_held(0), foot_r1(0.0),
    foot_r2(0.0), nbuffer(0), bufbit(0), layers_made(0), frozen(0)
{
  const std::string cmd = "Fix sphcast/inlet";
  if (narg < 15) utils::missing_cmd_args(FLERR, "fix sphcast/inlet", error);
  if (!atom->rho_flag || !atom->vest_flag)
    error->all(FLERR, "Fix sphcast/inlet requires atom_style sph (rho, drho, vest)");
  if (domain->dimension != 3)
    error->all(FLERR, "Fix sphcast/inlet: dimension {} is not supported (3d only)",
               domain->dimension);

  // TYPE dx DX shape rect|disc CX CY CZ NX NY NZ SIZE1 [SIZE2]
  itype = sphcast::parse_int(error, cmd, "atom type", arg[3]);
  if (itype < 1 || itype > atom->ntypes)
    error->all(FLERR, "{}: atom type {} is not within 1-{}", cmd, arg[3], atom->ntypes);
  if (strcmp(arg[4], "dx") != 0) error->all(FLERR, "{}: expected dx, not {}", cmd, arg[4]);
  dx = sphcast::parse_number(error, cmd, "dx", arg[5]);
  if (!(dx > 0.0)) error->all(FLERR, "{}: dx {} must be > 0", cmd, arg[5]);
  if (strcmp(arg[6], "shape") != 0) error->all(FLERR, "{}: expected shape, not {}", cmd, arg[6]);
  if (strcmp(arg[7], "rect") == 0) shape = SHAPE_RECT;
  else if (strcmp(arg[7], "disc") == 0) shape = SHAPE_DISC;
  else error->all(FLERR, "{}: unknown shape {} (rect or disc)", cmd, arg[7]);
  const char *cname[3] = {"CX", "CY", "CZ"}, *nname[3] = {"NX", "NY", "NZ"};
  for (int k = 0; k < 3; k++) {
    centre[k] = sphcast::parse_number(error, cmd, cname[k], arg[8 + k]);
    nrm[k] = sphcast::parse_number(error, cmd, nname[k], arg[11 + k]);
  }
  // scaled by its largest component first, so that neither 1e200 nor 1e-200 components
  // over- or underflow the length
  const double nmax = std::max({std::fabs(nrm[0]), std::fabs(nrm[1]), std::fabs(nrm[2])});
  if (!(nmax > 0.0))
    error->all(FLERR, "{}: normal {} {} {} is the zero vector", cmd, arg[11], arg[12], arg[13]);
  for (int k = 0; k < 3; k++) nrm[k] /= nmax;
  const double nn = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
  for (int k = 0; k < 3; k++) nrm[k] /= nn;
  size1 = sphcast::parse_number(error, cmd, shape == SHAPE_RECT ? "SIZE1" : "diameter", arg[14]);
  if (!(size1 > 0.0)) error->all(FLERR, "{}: size {} must be > 0", cmd, arg[14]);
  int iarg = 15;
  if (shape == SHAPE_RECT) {
    if (narg < 16) utils::missing_cmd_args(FLERR, "fix sphcast/inlet shape rect", error);
    size2 = sphcast::parse_number(error, cmd, "SIZE2", arg[15]);
    if (!(size2 > 0.0)) error->all(FLERR, "{}: size {} must be > 0", cmd, arg[15]);
    iarg = 16;
  }

  for (int k = 0; k < 3; k++)
    if (centre[k] < domain->boxlo[k] || centre[k] > domain->boxhi[k])
      error->all(FLERR, "{}: inlet outside the box: centre {} {} {} ({} = {} not in {} {})", cmd,
                 arg[8], arg[9], arg[10], cname[k], arg[8 + k], domain->boxlo[k],
                 domain->boxhi[k]);

  int have_vel = 0, have_flow = 0;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key != "velocity" && key != "flow" && key != "until/volume" && key != "until/time" &&
        key != "rho" && key != "buffer")
      error->all(FLERR, "{}: unknown keyword {}", cmd, key);
    if (iarg + 1 >= narg) error->all(FLERR, "{}: keyword {} needs a value", cmd, key);
    const char *val = arg[iarg + 1];
    if (key == "buffer") {
      nbuffer = sphcast::parse_int(error, cmd, key, val);
      if (nbuffer < 0 || nbuffer > 10)
        error->all(FLERR, "{}: buffer {} must be 0 to 10 layers", cmd, val);
      iarg += 2;
      continue;
    }
    if ((key == "velocity" || key == "flow") && utils::strmatch(val, "^v_")) {
      if (!val[2]) error->all(FLERR, "{}: {} {} names no variable", cmd, key, val);
      rate_var = val + 2;
      (key == "velocity" ? have_vel : have_flow) = 1;
      iarg += 2;
      continue;
    }
    const double x = sphcast::parse_number(error, cmd, key, val);
    if (!(x > 0.0)) error->all(FLERR, "{}: {} {} must be > 0", cmd, key, val);
    if (key == "velocity") {
      have_vel = 1;
      vel = x;
    } else if (key == "flow") {
      have_flow = 1;
      flow = x;
    } else if (key == "until/volume") {
      until_volume = x;
    } else if (key == "until/time") {
      until_time = x;
    } else if (key == "rho") {
      rho_given = 1;
      rho_in = x;
    }
    iarg += 2;
  }
  if (have_vel && have_flow)
    error->all(FLERR, "{}: velocity and flow exclude each other (give one)", cmd);
  if (!have_vel && !have_flow) error->all(FLERR, "{}: needs velocity V or flow Q", cmd);
  flow_mode = have_flow;

  // in-plane axes: for a normal along a box axis the other two axes in index order
  int axis = -1;
  for (int k = 0; k < 3; k++)
    if (nrm[(k + 1) % 3] == 0.0 && nrm[(k + 2) % 3] == 0.0) axis = k;
  if (axis >= 0) {
    const int a = axis == 0 ? 1 : 0, b = axis == 2 ? 1 : 2;
    for (int k = 0; k < 3; k++) {
      t1[k] = k == a ? 1.0 : 0.0;
      t2[k] = k == b ? 1.0 : 0.0;
    }
  } else {
    if (shape == SHAPE_RECT)
      error->all(FLERR, "{}: shape rect needs a normal along a box axis, not {} {} {}", cmd,
                 arg[11], arg[12], arg[13]);
    int e = 0;
    for (int k = 1; k < 3; k++)
      if (std::fabs(nrm[k]) < std::fabs(nrm[e])) e = k;
    double u[3] = {0.0, 0.0, 0.0};
    u[e] = 1.0;
    const double un = u[0] * nrm[0] + u[1] * nrm[1] + u[2] * nrm[2];
    for (int k = 0; k < 3; k++) u[k] -= un * nrm[k];
    const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int k = 0; k < 3; k++) t1[k] = u[k] / ul;
    t2[0] = nrm[1] * t1[2] - nrm[2] * t1[1];
    t2[1] = nrm[2] * t1[0] - nrm[0] * t1[2];
    t2[2] = nrm[0] * t1[1] - nrm[1] * t1[0];
  }

  // the patch lattice: (s1, s2) offsets from the centre; the sites examined are counted in
  // double first, so that a dx far below the patch size is an error, not an int overflow or a
  // loop over billions of sites
  const double sites = shape == SHAPE_RECT
      ? std::floor(size1 / dx + LAYER_TOL) * std::floor(size2 / dx + LAYER_TOL)
      : 4.0 * std::pow(std::ceil(0.5 * size1 / dx) + 1.0, 2);
  if (!(sites <= MAX_PATCH_SITES))
    error->all(FLERR, "{}: the patch of size {} spans {:.3g} lattice sites of dx {} (at most {:g})",
               cmd, shape == SHAPE_RECT ? fmt::format("{} x {}", arg[14], arg[15]) : arg[14],
               sites, arg[5], MAX_PATCH_SITES);
  if (shape == SHAPE_RECT) {
    const int n1 = (int) std::floor(size1 / dx + LAYER_TOL);
    const int n2 = (int) std::floor(size2 / dx + LAYER_TOL);
    if (n1 < 1 || n2 < 1)
      error->all(FLERR, "{}: rect {} x {} holds no lattice point of dx {}", cmd, arg[14], arg[15],
                 arg[5]);
    for (int i = 0; i < n1; i++)
      for (int j = 0; j < n2; j++) {
        patch.push_back((i - 0.5 * (n1 - 1)) * dx);
        patch.push_back((j - 0.5 * (n2 - 1)) * dx);
      }
  } else {
    const double r = 0.5 * size1;
    const int m = (int) std::ceil(r / dx) + 1;
    for (int i = -m; i < m; i++)
      for (int j = -m; j < m; j++) {
        const double s1 = (i + 0.5) * dx, s2 = (j + 0.5) * dx;
        if (s1 * s1 + s2 * s2 <= r * r * (1.0 + LAYER_TOL)) {
          patch.push_back(s1);
          patch.push_back(s2);
        }
      }
    if (patch.empty())
      error->all(FLERR, "{}: disc of diameter {} holds no lattice point of dx {}", cmd, arg[14],
                 arg[5]);
  }
  const double nlayer = 0.5 * patch.size();
  const double vlayer = nlayer * dx * dx * dx;
  if (rate_var.empty()) {
    if (flow_mode) vel = flow / (nlayer * dx * dx);
    else flow = vel * nlayer * dx * dx;
  } else {
    vel = flow = 0.0;    // until the variable is evaluated (run setup)
  }

  if (until_volume > 0.0) max_layers = (bigint) std::floor(until_volume / vlayer + LAYER_TOL);
  t0 = current_time();
  t_ref = t0;
  t_end = std::numeric_limits<double>::infinity();
  if (until_time > 0.0) {
    if (rate_var.empty()) {    // the layers due within T: a count
      const bigint m = (bigint) std::floor(until_time * flow / vlayer + LAYER_TOL);
      max_layers = max_layers < 0 ? m : std::min(max_layers, m);
    } else {                   // a variable rate: no travel after t0 + T
      t_end = t0 + until_time;
    }
  }
  if (nbuffer > 0) {
    if (igroup == 0)
      error->all(FLERR, "Fix sphcast/inlet: buffer {} needs a fix group other than all (the "
                        "buffer particles are outside the group until they cross the patch)",
                 nbuffer);
    const int ig = group->find_or_create(fmt::format("{}_buffer", id).c_str());
    bufbit = group->bitmask[ig];
  }

  force_reneighbor = 1;
  next_reneighbor = -1;
  nevery = 1;
  restart_global = 1;
  vector_flag = 1;
  size_vector = 6;
  global_freq = 1;
  extvector = 0;
}

/* ---------------------------------------------------------------------- */

int FixSPHCastInlet::setmask()
{
  return PRE_EXCHANGE | END_OF_STEP | (nbuffer > 0 ? INITIAL_INTEGRATE : 0);
}

/* ---------------------------------------------------------------------- */

void FixSPHCastInlet::init()
{
  if (!rho_given) {
    auto *pair = dynamic_cast<PairSPHCast *>(force->pair_match("^sphcast", 0));
    if (!pair)
      error->all(FLERR, "Fix sphcast/inlet requires pair_style sphcast (for rho0 of type {}) "
                        "or the keyword rho", itype);
    rho_in = pair->model().rho0[itype];
    if (!(rho_in > 0.0))
      error->all(FLERR, "Fix sphcast/inlet: rho0 of type {} is not set (pair_coeff)", itype);
  }
  {
    // pair sphcast gives types that hold only wall particles a zero cutoff among themselves:
    // metal poured with such a type would feel no wall of its type
    auto *pair = dynamic_cast<PairSPHCast *>(force->pair_match("^sphcast", 0));
    if (pair && (int) pair->wall_only_types().size() > itype && pair->wall_only_types()[itype])
      error->all(FLERR,
                 "Fix sphcast/inlet: type {} holds only wall particles of fix sphcast/wall; "
                 "pour a fluid type",
                 itype);
  }
  if (!rate_var.empty()) {
    ivar = input->variable->find(rate_var.c_str());
    if (ivar < 0)
      error->all(FLERR, "Fix sphcast/inlet: variable {} (v_{}) does not exist", rate_var,
                 rate_var);
    if (!input->variable->equalstyle(ivar))
      error->all(FLERR, "Fix sphcast/inlet: variable {} (v_{}) is not equal-style", rate_var,
                 rate_var);
  }
  if (atom->rmass_flag)
    error->all(FLERR, "Fix sphcast/inlet needs per-type masses (atom_style sph), not rmass");
  if (!atom->mass_setflag || !atom->mass_setflag[itype])
    error->all(FLERR, "Fix sphcast/inlet: mass of type {} is not set", itype);
  if (atom->tag_enable == 0) error->all(FLERR, "Fix sphcast/inlet needs atom IDs");
  if (nbuffer > 0) {
    // a buffer particle is moved by this fix alone until it crosses the patch: one that is
    // also in the group (e.g. 'group metal type 1' redone after read_restart, which brings
    // the groups back by itself) would be moved twice and integrated without its state
    int ibits = groupbit;    // the fix group and the groups the integrator moves
    for (auto &ifix : modify->get_fix_by_style("^sphcast/integrate")) ibits |= ifix->groupbit;
    bigint nboth = 0, nall = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & bufbit) && (atom->mask[i] & ibits)) nboth++;
    MPI_Allreduce(&nboth, &nall, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (nall > 0)
      error->all(FLERR,
                 "Fix sphcast/inlet: {} particles of its buffer group {}_buffer are also in "
                 "its group {} or fix sphcast/integrate's (a group command after read_restart? "
                 "the restart file brings the groups back; define them only for a new run)",
                 nall, id, group->names[igroup]);
  }
}

/* ---------------------------------------------------------------------- */

double FixSPHCastInlet::current_time() const
{
  return update->atime + (double) (update->ntimestep - update->atimestep) * update->dt;
}

// number of layers due at time t and not yet injected
bigint FixSPHCastInlet::layers_due(double t) const
{
  bigint k = (bigint) std::floor(travel(t) / dx + LAYER_TOL);
  if (max_layers >= 0 && k > max_layers) k = max_layers;
  return k - layers_done;
}

// layers that should exist at time t (the buffer runs nbuffer layers ahead of the schedule)
bigint FixSPHCastInlet::layers_to_make(double t) const
{
  bigint k = (bigint) std::floor(travel(t) / dx + nbuffer + LAYER_TOL);
  if (max_layers >= 0 && k > max_layers) k = max_layers;
  return k;
}

// the distance the inflow has travelled along n at time t: at the constant rate, or at the
// variable's last value since it was evaluated (with until/time, none after t0 + T)
double FixSPHCastInlet::travel(double t) const
{
  return s_ref + vel * std::max(0.0, std::min(t, t_end) - t_ref);
}

// variable rate: bring the distance to now, then evaluate the rate for the next step (a
// negative value holds the pour: rate 0)
void FixSPHCastInlet::advance_rate()
{
  const double t = current_time();
  s_ref = travel(t);
  t_ref = std::max(t_ref, t);
  modify->clearstep_compute();
  const double value = input->variable->compute_equal(ivar);
  modify->addstep_compute(update->ntimestep + 1);
  if (!std::isfinite(value))
    error->all(FLERR, "Fix sphcast/inlet: variable {} is {} at step {}", rate_var, value,
               update->ntimestep);
  const double area = 0.5 * patch.size() * dx * dx;
  // after until/time nothing travels: the buffer's layers stand at the patch (as in a hold)
  const bool over = t >= t_end;
  const double r = over ? 0.0 : std::max(0.0, value);
  vel = flow_mode ? r / area : r;
  flow = vel * area;
}

// ask for a re-neighbouring on the next step when a layer will be due then
void FixSPHCastInlet::schedule_next()
{
  const double tn = current_time() + update->dt;
  if (layers_due(tn) > 0 || (nbuffer > 0 && layers_to_make(tn) > layers_made))
    next_reneighbor = update->ntimestep + 1;
}

// the buffer moves at V along n, unless the pour is held
void FixSPHCastInlet::initial_integrate(int)
{
  if (frozen) return;
  double **x = atom->x;
  double **v = atom->v;
  double **vest = atom->vest;
  const int *mask = atom->mask;
  const double step = vel * update->dt;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & bufbit)
      for (int c = 0; c < 3; c++) {
        x[i][c] += step * nrm[c];
        v[i][c] = vest[i][c] = vel * nrm[c];
      }
}

/* ---------------------------------------------------------------------- */

// variable rate: evaluated once the run's setup has built the lists (a compute in the
// variable may need them); layers due at the setup itself use the last value (restart file)
void FixSPHCastInlet::setup(int)
{
  if (rate_var.empty()) return;
  advance_rate();
  schedule_next();
}

void FixSPHCastInlet::setup_pre_exchange()
{
  inject();    // layers due at the start of the run (a restart, a run after a run)
  schedule_next();
}

void FixSPHCastInlet::pre_exchange()
{
  if (next_reneighbor != update->ntimestep) return;
  inject();
}

void FixSPHCastInlet::end_of_step()
{
  if (!rate_var.empty()) advance_rate();
  schedule_next();
}

/* ----------------------------------------------------------------------
   create the due layers (all ranks, the same list)
------------------------------------------------------------------------- */

// Is a particle of the group where the due layers would go: within the patch footprint
// (grown by dx/2) and less than dmax + dx/2 downstream of the patch plane, or anywhere
// upstream of it? Free flow keeps the last layer about dx downstream (it left at V).
bool FixSPHCastInlet::blocked(double dmax) const
{
  if (foot_r1 <= 0.0) {    // footprint of the lattice points, once
    auto *self = const_cast<FixSPHCastInlet *>(this);
    for (size_t p = 0; p < patch.size(); p += 2) {
      if (shape == SHAPE_DISC) {
        self->foot_r1 = std::max(foot_r1, std::sqrt(patch[p] * patch[p] + patch[p + 1] * patch[p + 1]));
      } else {
        self->foot_r1 = std::max(foot_r1, std::fabs(patch[p]));
        self->foot_r2 = std::max(foot_r2, std::fabs(patch[p + 1]));
      }
    }
    self->foot_r1 += 0.5 * dx;
    self->foot_r2 += 0.5 * dx;
  }
  double **x = atom->x;
  const int *mask = atom->mask;
  const double smax = dmax + 0.5 * dx;
  int flag = 0;
  for (int i = 0; i < atom->nlocal && !flag; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double r[3] = {x[i][0] - centre[0], x[i][1] - centre[1], x[i][2] - centre[2]};
    const double s = r[0] * nrm[0] + r[1] * nrm[1] + r[2] * nrm[2];
    if (s >= smax) continue;
    const double a1 = r[0] * t1[0] + r[1] * t1[1] + r[2] * t1[2];
    const double a2 = r[0] * t2[0] + r[1] * t2[1] + r[2] * t2[2];
    if (shape == SHAPE_DISC) flag = a1 * a1 + a2 * a2 <= foot_r1 * foot_r1;
    else flag = std::fabs(a1) <= foot_r1 && std::fabs(a2) <= foot_r2;
  }
  int any = 0;
  MPI_Allreduce(&flag, &any, 1, MPI_INT, MPI_MAX, world);
  return any != 0;
}

void FixSPHCastInlet::inject()
{
  const double t = current_time();
  const bigint due = layers_due(t);
  if (due > 0) {
    // metal in front of the patch (a full sprue): hold the pour and shift the schedule so
    // that the next layer is due now, at the patch; the volume stays count x dx^3
    // past the oldest due layer's entry
    const double ahead = travel(t) - (double) (layers_done + 1) * dx;
    const double dmax = std::max(0.0, ahead);
    if (blocked(dmax)) {
      if (ahead > 0.0) {
        s_ref -= ahead;    // the oldest due layer is due now, at the patch
        if (vel > 0.0) held += ahead / vel;
      }
      nheld++;
      frozen = 1;
      if (!warned_held && comm->me == 0)
        error->warning(FLERR, "Fix sphcast/inlet: metal in front of the patch at step {}: the "
                       "pour is held until it moves on (f_{}[5] is the time held)",
                       update->ntimestep, id);
      warned_held = 1;
      return;
    }
    frozen = 0;
    bigint got;
    if (nbuffer > 0) {
      got = convert();
    } else {
      got = create(layers_done + 1, layers_done + due, t, 0);
      layers_made = layers_done + due;
    }
    layers_done += due;
    ninjected += got;
    mass_injected = (double) ninjected * atom->mass[itype];
  }
  if (nbuffer > 0) {
    const bigint kmake = layers_to_make(t);
    if (kmake > layers_made) create(layers_made + 1, kmake, t, 1);
    layers_made = std::max(layers_made, kmake);
  }
}

// the buffer particles that crossed the patch plane join the group (all ranks)
bigint FixSPHCastInlet::convert()
{
  double **x = atom->x;
  double **v = atom->v;
  double **vest = atom->vest;
  double *rho = atom->rho;
  double *drho = atom->drho;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  std::vector<int> conv;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & bufbit)) continue;
    const double s = (x[i][0] - centre[0]) * nrm[0] + (x[i][1] - centre[1]) * nrm[1] +
        (x[i][2] - centre[2]) * nrm[2];
    if (s < -0.5 * dx) continue;    // still upstream (the next layer is dx behind)
    mask[i] = (mask[i] & ~bufbit) | groupbit;
    rho[i] = rho_in;
    drho[i] = 0.0;
    for (int c = 0; c < 3; c++) vest[i][c] = v[i][c];
    conv.push_back(i);
  }
  for (auto &ifix : modify->get_fix_by_style("^sphcast/integrate")) {
    auto *integ = dynamic_cast<FixSPHCastIntegrate *>(ifix);
    if (!integ) continue;
    for (double *r : {integ->rho_half, integ->rho_star}) {
      if (!r) continue;
      for (int i : conv)
        if (mask[i] & ifix->groupbit) r[i] = rho_in;
    }
  }
  bigint n = (bigint) conv.size(), ntot = 0;
  MPI_Allreduce(&n, &ntot, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  return ntot;
}

// create layers kfirst..klast where they are at time t, d = V (t - t_k) downstream of the
// patch (upstream, d < 0, for buffer layers); returns the number created
bigint FixSPHCastInlet::create(bigint kfirst, bigint klast, double t, int asbuffer)
{
  const int np = (int) (patch.size() / 2);
  const bigint ntotal = (klast - kfirst + 1) * np;
  if (ntotal <= 0) return 0;
  if (ntotal > MAXSMALLINT)
    error->all(FLERR, "Fix sphcast/inlet: {} particles due in one step (time step too large)",
               ntotal);
  std::vector<double> xs(3 * ntotal), vs(3 * ntotal);
  std::vector<int> types(ntotal, itype);
  bigint m = 0;
  for (bigint k = kfirst; k <= klast; k++) {
    double d = travel(t) - (double) k * dx;    // travelled since layer k's entry
    if (!asbuffer && d < 0.0) d = 0.0;                      // within the schedule tolerance
    for (int p = 0; p < np; p++, m++) {
      const double s1 = patch[2 * p], s2 = patch[2 * p + 1];
      for (int c = 0; c < 3; c++) {
        xs[3 * m + c] = centre[c] + s1 * t1[c] + s2 * t2[c] + d * nrm[c];
        vs[3 * m + c] = vel * nrm[c];
      }
    }
  }

  // Ghost atoms are rebuilt after this pre_exchange (comm->exchange clears them first);
  // dropping them now keeps the atom map, which the call rebuilds over nlocal + nghost,
  // clear of the ghost slots that the new atoms overwrite.
  atom->nghost = 0;
  const int nlocal_old = atom->nlocal;
  bigint natoms_old = 0, nlocal_b = nlocal_old;
  MPI_Allreduce(&nlocal_b, &natoms_old, 1, MPI_LMP_BIGINT, MPI_SUM, world);

  const int rc = lammps_create_atoms(lmp, (int) ntotal, nullptr, types.data(), xs.data(),
                                     vs.data(), nullptr, 0);
  if (rc < 0)
    error->all(FLERR, "Fix sphcast/inlet: lammps_create_atoms failed at step {}",
               update->ntimestep);

  double *rho = atom->rho;
  double *drho = atom->drho;
  double **v = atom->v;
  double **vest = atom->vest;
  int *mask = atom->mask;
  for (int i = nlocal_old; i < atom->nlocal; i++) {
    mask[i] |= asbuffer ? bufbit : groupbit;
    rho[i] = rho_in;
    drho[i] = 0.0;
    vest[i][0] = v[i][0];
    vest[i][1] = v[i][1];
    vest[i][2] = v[i][2];
  }

  // the leap-frog's mid-step and force-time densities of the new atoms: this step's
  // final_integrate reads the first, a restart or continued run the second
  if (!asbuffer)
    for (auto &ifix : modify->get_fix_by_style("^sphcast/integrate")) {
      auto *integ = dynamic_cast<FixSPHCastIntegrate *>(ifix);
      if (!integ) continue;
      for (double *r : {integ->rho_half, integ->rho_star}) {
        if (!r) continue;
        for (int i = nlocal_old; i < atom->nlocal; i++)
          if (mask[i] & ifix->groupbit) r[i] = rho_in;
      }
    }

  const bigint created = atom->natoms - natoms_old;
  if (created != ntotal && !warned_lost && comm->me == 0) {
    error->warning(FLERR,
                   "Fix sphcast/inlet: {} of {} inlet particles fell outside the box at step {} "
                   "and were not created",
                   ntotal - created, ntotal, update->ntimestep);
  }
  if (created != ntotal) warned_lost = 1;
  return created;
}

/* ----------------------------------------------------------------------
   thermo: count, volume count dx^3, mass count m, layers
------------------------------------------------------------------------- */

double FixSPHCastInlet::compute_vector(int n)
{
  if (n == 0) return (double) ninjected;
  if (n == 1) return (double) ninjected * dx * dx * dx;
  if (n == 2) return mass_injected;
  if (n == 3) return (double) layers_done;
  if (n == 4) return held;
  // the rate now: 0 once until/volume or until/time has ended the pour
  if (max_layers >= 0 && layers_done >= max_layers) return 0.0;
  if (current_time() >= t_end) return 0.0;
  return flow;
}

/* ----------------------------------------------------------------------
   restart: the schedule origin and the counters
------------------------------------------------------------------------- */

void FixSPHCastInlet::write_restart(FILE *fp)
{
  // a constant rate's schedule is its origin, shifted by the holds (the first 9 values are
  // all it reads back); a variable rate's needs the travel state too
  const double origin = rate_var.empty() ? t_ref - s_ref / vel : t0;
  double list[12] = {origin, (double) layers_done, (double) ninjected, mass_injected,
                     0.5 * patch.size(), held, (double) nheld, (double) layers_made,
                     (double) frozen, s_ref, t_ref, vel};
  if (comm->me == 0) {
    int size = 12 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 12, fp);
  }
}

void FixSPHCastInlet::restart(char *buf)
{
  auto list = (double *) buf;
  t0 = list[0];
  layers_done = (bigint) list[1];
  ninjected = (bigint) list[2];
  mass_injected = list[3];
  held = list[5];
  nheld = (bigint) list[6];
  layers_made = (bigint) list[7];
  frozen = (int) list[8];
  if (rate_var.empty()) {    // a constant rate reads only the first 9 values (a 9-value file works)
    s_ref = 0.0;
    t_ref = t0;
  } else {
    s_ref = list[9];
    t_ref = list[10];
    vel = list[11];
    flow = vel * 0.5 * patch.size() * dx * dx;
    if (until_time > 0.0) t_end = t0 + until_time;
  }
  if ((bigint) list[4] != (bigint) (patch.size() / 2) && comm->me == 0)
    error->warning(FLERR,
                   "Fix sphcast/inlet {}: the restart's patch had {} points, this one has {}; "
                   "the schedule continues by layer count",
                   id, (bigint) list[4], (bigint) (patch.size() / 2));
}
