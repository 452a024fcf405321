/* ----------------------------------------------------------------------
   sphcast: fix sphcast/wall, the wall lattice and the normals: normals from a per-atom
   vector or derived from the wall particles' lattice (auto), and the surface layer
   (the first layer, and the concave corners of guard/corners) the guard uses.
   See docs/fix_sphcast_wall.md.
------------------------------------------------------------------------- */

#include "fix_sphcast_wall.h"

#include "pair_sphcast.h"
#include "sphcast_group.h"
#include "sphcast_kernels.h"
#include "sphcast_parse.h"
#include "sphcast_physics.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <Eigen/Dense>

#include <cmath>
#include <cstring>
#include <algorithm>
#include <array>
#include <unordered_map>
#include <unordered_set>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace sphcast;

namespace {
// The wall particles of every rank on their lattice of spacing dx (built once, at setup):
// site indices from the lowest position, the occupied sites as keys. Keys are offset by 1 in
// each direction, so a site one step outside the walls' bounding box has a key too.
struct WallLattice {
  int dim;
  double dx, lo[3];
  long long nx[3];    // sites per direction within the bounding box
  std::unordered_set<long long> occupied;

  static long long key(const long long *ix)
  {
    return ((ix[0] + 1) * 2000003LL + (ix[1] + 1)) * 2000003LL + (ix[2] + 1);
  }
  void index(const double *p, long long *ix) const
  {
    for (int k = 0; k < 3; k++) ix[k] = dim == 2 && k == 2 ? 0 : std::llround((p[k] - lo[k]) / dx);
  }
  bool has(const long long *ix) const { return occupied.count(key(ix)) != 0; }
  // with normals: the wall particle's normal at a site (nullptr: no wall particle there)
  std::unordered_map<long long, std::array<double, 3>> nrm;
  const double *normal_at(const long long *ix) const
  {
    const auto it = nrm.find(key(ix));
    return it == nrm.end() ? nullptr : it->second.data();
  }
};

// every wall particle's site (all ranks'), and with normal != nullptr its normal too
WallLattice wall_lattice(LAMMPS *lmp, int groupbit, double dx, double **normal = nullptr)
{
  Atom *atom = lmp->atom;
  WallLattice L;
  L.dim = lmp->domain->dimension;
  L.dx = dx;
  const int nv = normal ? 6 : 3;
  std::vector<double> mine;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) {
      for (int k = 0; k < 3; k++) mine.push_back(atom->x[i][k]);
      if (normal)
        for (int k = 0; k < 3; k++) mine.push_back(normal[i][k]);
    }
  const int nprocs = lmp->comm->nprocs;
  int nme = (int) mine.size();
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Allgather(&nme, 1, MPI_INT, counts.data(), 1, MPI_INT, lmp->world);
  int ntot = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = ntot;
    ntot += counts[p];
  }
  std::vector<double> all(ntot);
  MPI_Allgatherv(mine.data(), nme, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
                 MPI_DOUBLE, lmp->world);
  double hi[3] = {-1e300, -1e300, -1e300};
  for (int k = 0; k < 3; k++) L.lo[k] = 1e300;
  for (int p = 0; p < ntot; p += nv)
    for (int k = 0; k < 3; k++) {
      L.lo[k] = std::min(L.lo[k], all[p + k]);
      hi[k] = std::max(hi[k], all[p + k]);
    }
  for (int k = 0; k < 3; k++) L.nx[k] = std::llround((hi[k] - L.lo[k]) / dx) + 1;
  if (L.dim == 2) L.nx[2] = 1;
  L.occupied.reserve(ntot / nv * 2);
  if (normal) L.nrm.reserve(ntot / nv * 2);
  for (int p = 0; p < ntot; p += nv) {
    long long ix[3];
    L.index(&all[p], ix);
    L.occupied.insert(WallLattice::key(ix));
    if (normal) L.nrm[WallLattice::key(ix)] = {all[p + 3], all[p + 4], all[p + 5]};
  }
  return L;
}
}    // namespace

/* ----------------------------------------------------------------------
   normals: from a per-atom vector (d2_NAME) or derived from the wall particles
------------------------------------------------------------------------- */

void FixSPHCastWall::set_normals()
{
  if (normals_auto) {
    auto_normals();
    return;
  }
  int flag, cols;
  const int idx = atom->find_custom(normals_name.c_str(), flag, cols);
  double **src = atom->darray[idx];
  const int *mask = atom->mask;
  int bad = 0;
  tagint badtag = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double n2 = src[i][0] * src[i][0] + src[i][1] * src[i][1] + src[i][2] * src[i][2];
    if (!(n2 > 0.0) || !std::isfinite(n2)) {
      bad = 1;
      badtag = atom->tag[i];
      continue;
    }
    const double in = 1.0 / std::sqrt(n2);
    for (int k = 0; k < 3; k++) normal[i][k] = src[i][k] * in;
  }
  int any;
  MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) {
    tagint t;
    MPI_Allreduce(&badtag, &t, 1, MPI_LMP_TAGINT, MPI_MAX, world);
    error->all(FLERR, "Fix sphcast/wall: normals {} is zero or not finite for wall particle {}",
               normals_name, t);
  }
}

/* ----------------------------------------------------------------------
   guard: the surface flag (surf) of each wall particle, once at setup. On the dx
   lattice of the walls, b is a surface particle when the site one step along its normal
   (axis steps round(n_k / max|n|)) holds no wall particle: the first layer, not the ones
   behind it.
------------------------------------------------------------------------- */

void FixSPHCastWall::set_surface()
{
  double **x = atom->x;
  const int *mask = atom->mask;
  guard_dx = mean_spacing(atom, groupbit, pair->rho0, domain->dimension, world, 0.0);
  const WallLattice L = wall_lattice(lmp, groupbit, guard_dx, guard_corners ? normal : nullptr);
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double *n = normal[i];
    const double nmax = std::max({std::fabs(n[0]), std::fabs(n[1]), std::fabs(n[2])});
    long long i0[3], ix[3];
    L.index(x[i], i0);
    for (int k = 0; k < 3; k++) ix[k] = i0[k];
    if (nmax > 0.0)
      for (int k = 0; k < L.dim; k++) ix[k] += std::llround(n[k] / nmax);
    surf[i] = L.has(ix) ? 0.0 : 1.0;
    if (!guard_corners || surf[i] == 0.0 || nmax == 0.0) continue;
    // in a concave corner (a wall particle within two steps in front of b's plane whose
    // normal turns from b's by more than 41 degrees: a floor beside a side wall, the foot of
    // a baffle) the fluid side is the intersection of the walls' half-spaces, so below b's
    // plane is inside whatever another wall particle says. (A staircase of a sloping wall
    // with smooth normals from a mesh has its next step in front of b's plane but about b's
    // normal: not a corner. With normals auto its step particles turn by 45 degrees and
    // the whole staircase counts as corners: docs/fix_sphcast_wall.md.)
    const double inrm = 1.0 / std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const int kz = L.dim == 3 ? 2 : 0;
    for (int a = -2; a <= 2 && surf[i] == 1.0; a++)
      for (int c = -2; c <= 2 && surf[i] == 1.0; c++)
        for (int e = -kz; e <= kz; e++) {
          if ((a * n[0] + c * n[1] + e * n[2]) * inrm < 0.25) continue;
          const long long iy[3] = {i0[0] + a, i0[1] + c, i0[2] + e};
          const double *m = L.normal_at(iy);
          if (!m) continue;
          const double mm = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
          if (mm > 0.0 && (m[0] * n[0] + m[1] * n[1] + m[2] * n[2]) * inrm / mm < 0.75) {
            surf[i] = 2.0;
            break;
          }
        }
  }
}

/* ----------------------------------------------------------------------
   normals auto: wall particles on a lattice of spacing dx = (m/rho0)^(1/d). The normal of b
   points to the nearest lattice site(s) inside the walls' bounding box that hold no wall
   particle, i.e. into the cavity (ties, as at corners, are averaged). Outside the bounding
   box counts as outside the mould, which is right for boxes, tanks and channels; moulds
   whose outer surface is not their bounding box need 'normals NAME'.
------------------------------------------------------------------------- */

void FixSPHCastWall::auto_normals()
{
  const int dim = domain->dimension;
  double **x = atom->x;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  // spacing from the wall particles' volume; all wall positions on every rank, on their lattice
  const double dx = mean_spacing(atom, groupbit, pair->rho0, dim, world, 0.0);
  const WallLattice L = wall_lattice(lmp, groupbit, dx);
  const long long *nx = L.nx;

  const int K = 8;    // search reach in lattice units (walls up to 8 layers thick)
  int bad = 0;
  tagint badtag = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    long long ix[3];
    L.index(x[i], ix);
    double best = 1e300, n[3] = {0.0, 0.0, 0.0};
    int limit = K;
    for (int c = 1; c <= limit; c++) {
      const int kz = dim == 3 ? c : 0;
      for (int a = -c; a <= c; a++)
        for (int b = -c; b <= c; b++)
          for (int e = -kz; e <= kz; e++) {
            if (std::max({std::abs(a), std::abs(b), std::abs(e)}) != c) continue;    // shell c
            const long long s[3] = {ix[0] + a, ix[1] + b, ix[2] + e};
            bool inside = true;
            for (int k = 0; k < dim; k++) inside = inside && s[k] >= 0 && s[k] < nx[k];
            if (!inside || L.has(s)) continue;
            const double d2 = double(a) * a + double(b) * b + double(e) * e;
            const double il = 1.0 / std::sqrt(d2);
            if (d2 < best - 1e-9) {
              best = d2;
              n[0] = a * il;
              n[1] = b * il;
              n[2] = e * il;
            } else if (d2 < best + 1e-9) {
              n[0] += a * il;
              n[1] += b * il;
              n[2] += e * il;
            }
          }
      if (best < 1e299 && limit == K) limit = std::min(K, (int) std::ceil(c * std::sqrt(dim)));
    }
    const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(nn > 0.0)) {
      bad = 1;
      badtag = atom->tag[i];
      continue;
    }
    for (int k = 0; k < 3; k++) normal[i][k] = n[k] / nn;
  }
  int any;
  MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) {
    tagint t;
    MPI_Allreduce(&badtag, &t, 1, MPI_LMP_TAGINT, MPI_MAX, world);
    error->all(FLERR,
               "Fix sphcast/wall: normals auto found no cavity side for wall particle {} (not on "
               "a lattice, or no empty site within {} spacings): use 'normals NAME'",
               t, K);
  }
}
