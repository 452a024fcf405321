/* ----------------------------------------------------------------------
   sphcast: compute sphcast/fill

   Casting metrics of a mould fill, over the metal (the compute group):
     fill fraction   sum_{i in cavity} m_i/rho_i / V_cavity
     free surface    div r_i = - sum_j V_j x_ij . grad_i W_ij  below a threshold
                     (Lee et al. 2008, J. Comput. Phys. 227: about DIM inside the fluid,
                     about DIM/2 on a plane free surface)
     first arrival   the first time a metal particle came within a distance R of a
                     wall particle (the last-to-fill map)
   See docs/compute_sphcast_fill.md.
------------------------------------------------------------------------- */

#include "compute_sphcast_fill.h"

#include "sphcast_group.h"
#include "sphcast_kernels.h"
#include "sphcast_parse.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_sphcast.h"
#include "region.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace sphcast;

/* ---------------------------------------------------------------------- */

ComputeSPHCastFill::ComputeSPHCastFill(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), vcrit(0.5), arrival_r(0.0), arrival_set(0), region(nullptr),
    speed_region(nullptr),
    wallgroup(-1), wallbit(0), idx_time(-1), idx_flag(-1), h(0.0), rho0(nullptr), kernel(KernelKind::CUBIC), list(nullptr),
    pair(nullptr), acc(nullptr), nmax_acc(0), evaluated(-1), nmax(0)
{
  const std::string cmd = "compute sphcast/fill";
  if (narg < 4) utils::missing_cmd_args(FLERR, cmd, error);
  if (!atom->rho_flag) error->all(FLERR, "{} requires atom_style sph (rho)", cmd);
  volume = parse_number(error, cmd, "cavity volume", arg[3]);
  if (!(volume > 0.0) || !std::isfinite(volume))
    error->all(FLERR, "{}: cavity volume {} must be positive", cmd, arg[3]);
  surface = 0.85 * domain->dimension;

  for (int iarg = 4; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (key != "region" && key != "vcrit" && key != "surface" && key != "wall" &&
        key != "arrival" && key != "speed/region")
      error->all(FLERR, "{}: unknown keyword {}", cmd, key);
    if (iarg + 1 >= narg) error->all(FLERR, "{}: keyword {} needs a value", cmd, key);
    const char *val = arg[iarg + 1];
    if (key == "region") {
      region_id = val;
      if (!domain->get_region_by_id(region_id))
        error->all(FLERR, "{}: region {} does not exist", cmd, val);
    } else if (key == "speed/region") {
      speed_region_id = val;
      if (!domain->get_region_by_id(speed_region_id))
        error->all(FLERR, "{}: region {} does not exist", cmd, val);
    } else if (key == "wall") {
      wallgroup = group->find(val);
      if (wallgroup < 0) error->all(FLERR, "{}: wall group {} does not exist", cmd, val);
      if (wallgroup == igroup) error->all(FLERR, "{}: the wall group {} is the metal group", cmd, val);
      wallbit = group->bitmask[wallgroup];
    } else {
      const double v = parse_number(error, cmd, key, val);
      if (!(v > 0.0) || !std::isfinite(v))
        error->all(FLERR, "{}: {} value {} must be positive", cmd, key, val);
      if (key == "vcrit") vcrit = v;
      else if (key == "surface") surface = v;
      else { arrival_r = v; arrival_set = 1; }
    }
  }
  if (arrival_set && wallgroup < 0)
    error->all(FLERR, "{}: keyword arrival needs keyword wall (the wall group)", cmd);

  vector_flag = 1;
  size_vector = NVEC;
  extvector = 0;
  vector = vec;
  peratom_flag = 1;
  comm_reverse = 2;
  size_peratom_cols = 3;
  for (double &v : vec) v = 0.0;

  // first-arrival times live in an internal fix property/atom: they migrate with the
  // atoms, follow atom sorting and are written to restart files
  if (wallgroup >= 0) {
    fix_id = std::string(id) + "_ARRIVAL";
    if (!modify->get_fix_by_id(fix_id))
      modify->add_fix(fmt::format("{} all property/atom d_{}_at i_{}_af ghost no", fix_id, id, id));
  }
}

/* ---------------------------------------------------------------------- */

ComputeSPHCastFill::~ComputeSPHCastFill()
{
  if (modify && !fix_id.empty() && modify->nfix && modify->get_fix_by_id(fix_id))
    modify->delete_fix(fix_id);
  memory->destroy(array_atom);
  memory->destroy(acc);
}

/* ---------------------------------------------------------------------- */

void ComputeSPHCastFill::init()
{
  const std::string cmd = "compute sphcast/fill";
  evaluated = -1;    // a new run (run 0 after set ...): evaluate again on its first step
  auto *pair = dynamic_cast<PairSPHCast *>(force->pair_match("^sphcast", 0));
  if (!pair) error->all(FLERR, "{} requires pair_style sphcast", cmd);
  const PairSPHCast::Model model = pair->model();
  kernel = model.kernel;
  h = model.h;
  rho0 = model.rho0;
  if (!region_id.empty()) {
    region = domain->get_region_by_id(region_id);
    if (!region) error->all(FLERR, "{}: region {} does not exist", cmd, region_id);
  }
  if (!speed_region_id.empty()) {
    speed_region = domain->get_region_by_id(speed_region_id);
    if (!speed_region) error->all(FLERR, "{}: region {} does not exist", cmd, speed_region_id);
  }
  if (wallgroup >= 0) {
    int flag, cols;
    idx_time = atom->find_custom(fmt::format("{}_at", id).c_str(), flag, cols);
    idx_flag = atom->find_custom(fmt::format("{}_af", id).c_str(), flag, cols);
    if (idx_time < 0 || idx_flag < 0)
      error->all(FLERR, "{}: the arrival-time storage (fix {}) is missing", cmd, fix_id);
    if (!arrival_set) {
      arrival_r = 1.5 * mean_spacing(atom, wallbit, rho0, domain->dimension, world, h / 1.2);
    }
    const double cut = 2.0 * h;    // the pair's list is complete within its cutoff 2 h
    if (arrival_r > cut)
      error->all(FLERR, "{}: arrival distance {} exceeds the pair cutoff 2h = {}", cmd, arrival_r,
                 cut);
  }
  this->pair = pair;
}

/* ----------------------------------------------------------------------
   div r and free-surface flag of the metal, arrival at the wall (owned atoms)
------------------------------------------------------------------------- */

template <class Kernel> void ComputeSPHCastFill::divergence()
{
  double **x = atom->x;
  const double *rho = atom->rho;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_pair;
  Kernel W;
  W.set_h(h);
  const double cutsq = 4.0 * h * h;
  const double arrsq = arrival_r * arrival_r;
  const int *af = idx_flag >= 0 ? atom->ivector[idx_flag] : nullptr;
  const int wbit = af ? wallbit : 0;

  // acc[i] = {div r, arrived}: owned and, with newton, ghost atoms (reverse communicated)
  const int nclear = newton ? nall : nlocal;
  for (int i = 0; i < nclear; i++) acc[i][0] = acc[i][1] = 0.0;

  // the pair style's half list holds every pair within 2 h (the atoms have moved less than
  // half the skin since it was built); each pair adds to both particles
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    const int mi = mask[i];
    const bool im = mi & groupbit, iw = mi & wbit;
    if (!im && !iw) continue;
    const double massi = rmass ? rmass[i] : mass[type[i]];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const int mj = mask[j];
      const bool jm = mj & groupbit, jw = mj & wbit;
      if (!im && !jm) continue;    // wall-wall (or wall-other)
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= cutsq || rsq == 0.0) continue;
      const bool jstore = newton || j < nlocal;
      const double F = W.F(std::sqrt(rsq));
      if (im) acc[i][0] -= (rmass ? rmass[j] : mass[type[j]]) / rho[j] * rsq * F;
      if (jm && jstore) acc[j][0] -= massi / rho[i] * rsq * F;
      if (rsq < arrsq) {
        if (iw && jm) acc[i][1] = 1.0;
        if (jw && im && jstore) acc[j][1] = 1.0;
      }
    }
  }
  if (newton) comm->reverse_comm(this);
}

int ComputeSPHCastFill::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = acc[i][0];
    buf[m++] = acc[i][1];
  }
  return m;
}

void ComputeSPHCastFill::unpack_reverse_comm(int n, int *list_, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int i = list_[k];
    acc[i][0] += buf[m++];
    acc[i][1] = std::max(acc[i][1], buf[m++]);
  }
}

void ComputeSPHCastFill::evaluate()
{
  if (evaluated == update->ntimestep) return;
  evaluated = update->ntimestep;

  const int nlocal = atom->nlocal;
  if (atom->nmax > nmax) {
    memory->destroy(array_atom);
    nmax = atom->nmax;
    memory->create(array_atom, nmax, 3, "sphcast/fill:array_atom");
  }
  if (atom->nmax > nmax_acc) {
    memory->destroy(acc);
    nmax_acc = atom->nmax;
    memory->create(acc, nmax_acc, 2, "sphcast/fill:acc");
  }
  list = pair->list;
  if (!list) error->all(FLERR, "compute sphcast/fill: pair sphcast has no neighbour list yet");
  with_kernel(kernel, domain->dimension, [&](auto k) { divergence<decltype(k)>(); });

  double **x = atom->x;
  double **v = atom->v;
  const double *rho = atom->rho;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  double *at = idx_time >= 0 ? atom->dvector[idx_time] : nullptr;
  int *af = idx_flag >= 0 ? atom->ivector[idx_flag] : nullptr;
  const double now = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  for (int i = 0; i < nlocal; i++) {
    if (mask[i] & groupbit) {
      array_atom[i][1] = acc[i][0];
      array_atom[i][0] = acc[i][0] < surface ? 1.0 : 0.0;
    } else {
      array_atom[i][0] = array_atom[i][1] = 0.0;
      if (af && (mask[i] & wallbit) && !af[i] && acc[i][1] > 0.0) {
        af[i] = 1;
        at[i] = now;
      }
    }
  }
  if (region) region->prematch();
  if (speed_region) speed_region->prematch();

  // sums: volume in, mass in, fast surface, surface, outside, metal; maxima: surface |v|, |v|
  double sum[6] = {0, 0, 0, 0, 0, 0}, gsum[6];
  double mx[2] = {0.0, 0.0}, gmx[2];
  const double vc2 = vcrit * vcrit;
  for (int i = 0; i < nlocal; i++) {
    if (mask[i] & groupbit) {
      const double m = rmass ? rmass[i] : mass[type[i]];
      const double v2 = v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2];
      sum[5] += 1.0;
      if (!region || region->match(x[i][0], x[i][1], x[i][2])) {
        // a particle's volume m/rho, never more than its rest volume m/rho0 (a summation
        // density is below rho0 at a free surface)
        sum[0] += m / std::max(rho[i], rho0[type[i]]);
        sum[1] += m;
      } else {
        sum[4] += 1.0;
      }
      if (v2 > mx[1]) mx[1] = v2;
      if (array_atom[i][0] > 0.0 &&
          (!speed_region || speed_region->match(x[i][0], x[i][1], x[i][2]))) {
        sum[3] += 1.0;
        if (v2 > vc2) sum[2] += 1.0;
        if (v2 > mx[0]) mx[0] = v2;
      }
      array_atom[i][2] = -1.0;
    } else {
      array_atom[i][2] = (af && (mask[i] & wallbit) && af[i]) ? at[i] : -1.0;
    }
  }
  MPI_Allreduce(sum, gsum, 6, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(mx, gmx, 2, MPI_DOUBLE, MPI_MAX, world);
  vec[0] = gsum[0] / volume;
  vec[1] = gsum[1];
  vec[2] = std::sqrt(gmx[0]);
  vec[3] = gsum[3] > 0.0 ? gsum[2] / gsum[3] : 0.0;
  vec[4] = gsum[4];
  vec[5] = gsum[3];
  vec[6] = gsum[5];
  vec[7] = std::sqrt(gmx[1]);
}

/* ---------------------------------------------------------------------- */

void ComputeSPHCastFill::compute_vector()
{
  invoked_vector = update->ntimestep;
  evaluate();
}

void ComputeSPHCastFill::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  evaluate();
}

double ComputeSPHCastFill::memory_usage()
{
  return 3.0 * nmax * sizeof(double) + 2.0 * nmax_acc * sizeof(double);
}
