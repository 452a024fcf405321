/* ----------------------------------------------------------------------
   sphcast: fix sphcast/surface

   Surface tension of a liquid's free surface by the continuum surface force (CSF) of
   Brackbill, Kothe & Zemach (1992, J. Comput. Phys. 100:335) in the SPH form of Morris
   (2000, Int. J. Numer. Meth. Fluids 33:333): f = sigma kappa n delta_s. With only the
   liquid's particles present (a free surface), in three passes over a half (newton off)
   neighbour list of the fix group (docs/fix_sphcast_surface.md):
     1. colour gradient   g_i = sum_j V_j grad_i W_ij            (V_j = m_j / rho_j; it points
        into the liquid), colour c_i = sum_j V_j W_ij; surface weight
        omega_i = ramp(|g_i| h; 0.1, 0.3) ramp(c_i; 0.95, 0.85);
     2. curvature of each surface particle (omega_i > 0), n_i = -g_i/|g_i| (outward):
          kappa_i = (d-1) sum_j w_j (n_j - n_i) . grad_i W_ij / T_i,
          T_i = - sum_j w_j F_ij (r_ij^2 - (x_ij . n_i)^2),   w_j = omega_j V_j,
        the divergence of n normalised by the tangential moment of the same (truncated)
        neighbour set, so that it is exact for a circle or a sphere (a variant of the
        reproducing divergence of Adami, Hu & Adams 2010, J. Comput. Phys. 229:5011);
        moved to the surface dx/2 beyond the particle, kappa / (1 + kappa dx / (2 (d-1))),
        and clamped to |kappa| <= 1/dx;
     3. the curvature near the surface, kbar_i = sum_j omega_j kappa_j W_ij / sum_j omega_j W_ij,
        and the force F_i = 2 sigma_i kbar_i V_i g_i.
   The force of step 3 is exactly what pair sphcast's pressure term -m_j (P_i + P_j)/(rho_i
   rho_j) grad W gives a uniform pressure P = -sigma kbar near a free surface, so the drop
   is in balance when its pressure is sigma kappa (Laplace), whatever the truncated support.
   Ghost values by forward communication between the passes. No state between steps.
------------------------------------------------------------------------- */

#include "fix_sphcast_surface.h"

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

#include <cmath>
#include <algorithm>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace sphcast;

enum { COMM_GRADC = 0, COMM_KAPPA = 1 };

/* ----------------------------------------------------------------------
   fix ID group sphcast/surface sigma TYPES S [sigma TYPES S ...]
------------------------------------------------------------------------- */

FixSPHCastSurface::FixSPHCastSurface(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), sigma(nullptr), pair(nullptr), list(nullptr), dx(0.0), nmax(0), gradc(nullptr),
    omega(nullptr), kappa(nullptr), wkap(nullptr), vol(nullptr), acc(nullptr), out(nullptr), comm_mode(COMM_GRADC)
{
  const std::string cmd = "Fix sphcast/surface";
  if (narg < 6) utils::missing_cmd_args(FLERR, "fix sphcast/surface", error);
  if (!atom->rho_flag || !atom->vest_flag)
    error->all(FLERR, "Fix sphcast/surface requires atom_style sph (rho, drho, vest)");

  const int n = atom->ntypes;
  memory->create(sigma, n + 1, "sphcast/surface:sigma");
  for (int t = 0; t <= n; t++) sigma[t] = 0.0;
  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key != "sigma") error->all(FLERR, "{}: unknown keyword {}", cmd, key);
    if (iarg + 2 >= narg)
      error->all(FLERR, "{}: sigma needs a type (or range) and a value", cmd);
    int lo, hi;
    parse_types(error, cmd, arg[iarg + 1], n, lo, hi);
    const double s = parse_number(error, cmd, "sigma", arg[iarg + 2]);
    if (!(s >= 0.0)) error->all(FLERR, "{}: sigma {} must be >= 0", cmd, arg[iarg + 2]);
    for (int t = lo; t <= hi; t++) sigma[t] = s;
    iarg += 3;
  }

  comm_forward = 4;
  peratom_flag = 1;    // f_ID[1] curvature used, [2] surface weight, [3-5] outward normal
  size_peratom_cols = 5;
  peratom_freq = 1;
  grow();
}

/* ---------------------------------------------------------------------- */

FixSPHCastSurface::~FixSPHCastSurface()
{
  memory->destroy(sigma);
  memory->destroy(gradc);
  memory->destroy(omega);
  memory->destroy(kappa);
  memory->destroy(wkap);
  memory->destroy(vol);
  memory->destroy(acc);
  memory->destroy(out);
}

int FixSPHCastSurface::setmask()
{
  return POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixSPHCastSurface::init()
{
  pair = dynamic_cast<PairSPHCast *>(force->pair_match("^sphcast", 0));
  if (!pair) error->all(FLERR, "Fix sphcast/surface requires pair_style sphcast");
  // particle spacing from the particle volume m / rho0, averaged over the group
  dx = mean_spacing(atom, groupbit, pair->rho0, domain->dimension, world, pair->h_global / 1.5);
  neighbor->add_request(this, NeighConst::REQ_NEWTON_OFF);
}

void FixSPHCastSurface::init_list(int, NeighList *ptr)
{
  list = ptr;
}

void FixSPHCastSurface::setup(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixSPHCastSurface::grow()
{
  if (atom->nmax <= nmax && gradc) return;
  nmax = atom->nmax > 0 ? atom->nmax : 1;
  memory->destroy(gradc);
  memory->destroy(omega);
  memory->destroy(kappa);
  memory->destroy(wkap);
  memory->destroy(vol);
  memory->destroy(acc);
  memory->destroy(out);
  memory->create(gradc, nmax, 4, "sphcast/surface:gradc");
  memory->create(omega, nmax, "sphcast/surface:omega");
  memory->create(kappa, nmax, "sphcast/surface:kappa");
  memory->create(wkap, nmax, "sphcast/surface:wkap");
  memory->create(vol, nmax, "sphcast/surface:vol");
  memory->create(acc, nmax, 2, "sphcast/surface:acc");
  memory->create(out, nmax, 5, "sphcast/surface:out");
  for (int i = 0; i < nmax; i++)
    for (int k = 0; k < 5; k++) out[i][k] = 0.0;
  array_atom = out;
}

/* ---------------------------------------------------------------------- */

void FixSPHCastSurface::post_force(int)
{
  grow();
  with_kernel(pair->model().kernel, domain->dimension, [&](auto k) {
    using K = decltype(k);
    compute_force<K, K::dim>();
  });
}

/* ---------------------------------------------------------------------- */

template <class Kernel, int DIM> void FixSPHCastSurface::compute_force()
{
  double **x = atom->x;
  double **f = atom->f;
  const double *rho = atom->rho;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const double h = pair->h_global;
  Kernel W;
  W.set_h(h);
  const double cut2 = 4.0 * h * h;
  auto ramp = [](double w) { return w <= 0.0 ? 0.0 : (w >= 1.0 ? 1.0 : w); };
  // surface weight from |grad c| h and the colour deficit (g[3] = c)
  auto weight = [&](const double *g) {
    const double s = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) * h;
    return ramp((s - SURF_LO) / (SURF_HI - SURF_LO)) * ramp((C_HI - g[3]) / (C_HI - C_LO));
  };
  // outward unit normal of a particle with grad c != 0
  auto normal = [&](int i, double *n) {
    const double *g = gradc[i];
    const double gg = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    const double s = gg > 0.0 ? -1.0 / gg : 0.0;
    for (int k = 0; k < 3; k++) n[k] = s * g[k];
  };

  // the half list is a newton-off one: a pair of an owned and a ghost particle is on both
  // ranks, so every sum below is accumulated for owned particles only (no reverse comm)
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  // volumes of the group's particles (0 outside the group: they count as empty space)
  const double w0 = W.w(0.0);
  for (int i = 0; i < nall; i++) {
    vol[i] = (mask[i] & groupbit) ? (rmass ? rmass[i] : mass[type[i]]) / rho[i] : 0.0;
    gradc[i][0] = gradc[i][1] = gradc[i][2] = 0.0;
    gradc[i][3] = vol[i] * w0;    // the colour c = sum_j V_j W_ij, j = i included
  }

  // pass 1: colour gradient and colour of the owned particles, then to the ghosts; in
  // chunks of the list as in pair sphcast, so that the kernel evaluations vectorise:
  // (a) compact the pairs inside the support (both in the group: V > 0) with x_ij and r^2,
  // (b) F and W, (c) the sums in list order (the same sums as one plain loop)
  const double *const xx = &x[0][0];
  double *const gc = &gradc[0][0];    // contiguous nmax x 4
  constexpr int CHUNK = 64;
  alignas(64) int jb[CHUNK];
  alignas(64) double db[3][CHUNK], rb[CHUNK], Fb[CHUNK], wb[CHUNK];
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double vi = vol[i];
    if (!(vi > 0.0)) continue;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    const double xi = xx[3 * i], yi = xx[3 * i + 1], zi = xx[3 * i + 2];
    double g[4] = {0.0, 0.0, 0.0, 0.0};
    for (int j0 = 0; j0 < jnum; j0 += CHUNK) {
      const int j1 = std::min(jnum, j0 + CHUNK);
      int n = 0;
      for (int jj = j0; jj < j1; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const double dx0 = xi - xx[3 * j], dy0 = yi - xx[3 * j + 1], dz0 = zi - xx[3 * j + 2];
        const double rsq = dx0 * dx0 + dy0 * dy0 + dz0 * dz0;
        jb[n] = j;
        db[0][n] = dx0;
        db[1][n] = dy0;
        db[2][n] = dz0;
        rb[n] = rsq;
        n += (rsq < cut2) & (rsq > 0.0) & (vol[j] > 0.0);
      }
      for (int k = 0; k < n; k++) {    // no gathers: slow with current microcode
        const double r = std::sqrt(rb[k]);
        Fb[k] = W.F(r);
        wb[k] = W.w(r);
      }
      for (int k = 0; k < n; k++) {
        const int j = jb[k];
        const double F = Fb[k], w = wb[k];
        const double vfj = vol[j] * F;
        for (int c = 0; c < 3; c++) g[c] += vfj * db[c][k];
        g[3] += vol[j] * w;
        if (j < nlocal) {
          const double vfi = vi * F;
          double *gj = gc + 4 * j;
          for (int c = 0; c < 3; c++) gj[c] -= vfi * db[c][k];
          gj[3] += vi * w;
        }
      }
    }
    for (int k = 0; k < 4; k++) gradc[i][k] += g[k];
  }
  comm_mode = COMM_GRADC;
  comm->forward_comm(this, 4);
  for (int i = 0; i < nall; i++) {
    omega[i] = (mask[i] & groupbit) ? weight(gradc[i]) : 0.0;
    kappa[i] = wkap[i] = 0.0;
    acc[i][0] = acc[i][1] = 0.0;
  }

  const double kmax = 1.0 / dx, halfdx = 0.5 * dx / (DIM - 1);

  // pass 2: curvature of the owned surface particles (pairs of two surface particles), then
  // to the ghosts with its weight wkap (omega, or 0 where the tangential moment is too small
  // for a curvature). acc = (D, T).
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (!(omega[i] > 0.0)) continue;
    double ni[3];
    normal(i, ni);
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double D = 0.0, T = 0.0;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(omega[j] > 0.0)) continue;
      const double d[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
      const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (rsq >= cut2 || rsq == 0.0) continue;
      double nj[3];
      normal(j, nj);
      const double F = W.F(std::sqrt(rsq));
      const double dnn = (nj[0] - ni[0]) * d[0] + (nj[1] - ni[1]) * d[1] + (nj[2] - ni[2]) * d[2];
      const double wFj = omega[j] * vol[j] * F;
      const double dni = d[0] * ni[0] + d[1] * ni[1] + d[2] * ni[2];
      D += wFj * dnn;
      T -= wFj * (rsq - dni * dni);
      if (j < nlocal) {    // D_j: (n_i - n_j) . x_ji = dnn; T_j with n_j
        const double wFi = omega[i] * vol[i] * F;
        const double dnj = d[0] * nj[0] + d[1] * nj[1] + d[2] * nj[2];
        acc[j][0] += wFi * dnn;
        acc[j][1] -= wFi * (rsq - dnj * dnj);
      }
    }
    acc[i][0] += D;
    acc[i][1] += T;
  }
  for (int i = 0; i < nlocal; i++) {
    if (!(omega[i] > 0.0) || !(acc[i][1] >= TMIN)) continue;
    // the curvature at the particle's centre, moved to the surface dx/2 further out,
    // kappa / (1 + kappa dx / (2 (d-1))), clamped to 1 / dx
    const double k = std::max(-kmax, std::min(kmax, (DIM - 1) * acc[i][0] / acc[i][1]));
    kappa[i] = std::max(-kmax, std::min(kmax, k / (1.0 + k * halfdx)));
    wkap[i] = omega[i];
  }
  comm_mode = COMM_KAPPA;
  comm->forward_comm(this, 2);

  // pass 3: curvature near the surface, acc = (sum wkap kappa W, sum wkap W), j = i included
  double *const ac = &acc[0][0];    // contiguous nmax x 2
  for (int i = 0; i < nlocal; i++) {
    acc[i][0] = wkap[i] * kappa[i] * w0;
    acc[i][1] = wkap[i] * w0;
  }
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    const double wi = wkap[i], wki = wi * kappa[i];
    const double xi = xx[3 * i], yi = xx[3 * i + 1], zi = xx[3 * i + 2];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double num = 0.0, den = 0.0;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double wj = wkap[j];
      if (!(wi > 0.0 || wj > 0.0) || !(mask[j] & groupbit)) continue;
      const double d[3] = {xi - xx[3 * j], yi - xx[3 * j + 1], zi - xx[3 * j + 2]};
      const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (rsq >= cut2 || rsq == 0.0) continue;
      const double w = W.w(std::sqrt(rsq));
      num += wj * kappa[j] * w;
      den += wj * w;
      if (j < nlocal) {
        double *aj = ac + 2 * j;
        aj[0] += wki * w;
        aj[1] += wi * w;
      }
    }
    acc[i][0] += num;
    acc[i][1] += den;
  }

  // the force on the owned particles of the group with sigma > 0
  for (int i = 0; i < nlocal; i++) {
    double *o = out[i];
    o[0] = 0.0;
    o[1] = wkap[i];
    normal(i, o + 2);
    if (!(mask[i] & groupbit)) continue;
    const double s = sigma[type[i]];
    if (s == 0.0 || !(acc[i][1] > 0.0)) continue;
    const double kbar = acc[i][0] / acc[i][1];
    o[0] = kbar;
    const double c = 2.0 * s * kbar * vol[i];
    for (int k = 0; k < 3; k++) f[i][k] += c * gradc[i][k];
  }
}

/* ---------------------------------------------------------------------- */

int FixSPHCastSurface::pack_forward_comm(int n, int *lst, double *buf, int, int *)
{
  int m = 0;
  if (comm_mode == COMM_GRADC) {
    for (int k = 0; k < n; k++)
      for (int c = 0; c < 4; c++) buf[m++] = gradc[lst[k]][c];
  } else {
    for (int k = 0; k < n; k++) {
      buf[m++] = kappa[lst[k]];
      buf[m++] = wkap[lst[k]];
    }
  }
  return m;
}

void FixSPHCastSurface::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  if (comm_mode == COMM_GRADC) {
    for (int i = first; i < first + n; i++)
      for (int c = 0; c < 4; c++) gradc[i][c] = buf[m++];
  } else {
    for (int i = first; i < first + n; i++) {
      kappa[i] = buf[m++];
      wkap[i] = buf[m++];
    }
  }
}

double FixSPHCastSurface::memory_usage()
{
  return (double) nmax * 15 * sizeof(double);
}
