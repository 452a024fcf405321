/* ----------------------------------------------------------------------
   sphcast: fix sphcast/wall, the guard (docs/fix_sphcast_wall.md)

   `guard yes|F` (off by default): a last-resort kinematic guard. Before the forces, each
   fluid particle f takes b, its nearest *surface* wall particle (first layer: the lattice
   site one step along n_b holds no wall particle) within 0.75 dx, and s = (x_f - x_b).n_b,
   its height above the plane through x_b normal to n_b. When s < F dx (yes: F = 0, the
   plane of the first layer's centres, what the stability suite calls "inside a wall") and
   f is also below the plane of every other surface wall particle within 1.25 dx (which
   spares a particle beside a convex edge, whose wall particles face two ways), f is put
   back onto b's plane and the normal component of its velocity (v and vest) into the wall
   is removed; the ghosts then take the new values (a forward communication, only on a
   step with a correction). Pairs held on another rank reach the fluid particle's owner by
   a reverse communication. f_ID[1] counts the corrections since the fix was defined.
   `guard/corners yes` (off by default) adds a rule for concave corners: a surface wall
   particle with another wall particle within two lattice steps in front of its plane whose
   normal turns from its own by more than 41 degrees (a floor beside a side wall, the foot
   of a baffle) is a concave-corner particle. There the fluid side is the intersection of
   the walls' half-spaces, so f below the plane of any such particle within 1.25 dx is
   inside, and goes back onto the plane it is lowest below (checked before the rule above).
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

/* ----------------------------------------------------------------------
   guard: a fluid particle past the plane of its nearest wall particle goes back onto it
------------------------------------------------------------------------- */

void FixSPHCastWall::guard_step()
{
  double **x = atom->x;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_pair;
  if (atom->nmax > nmax_guard) {
    memory->destroy(guardbuf);
    nmax_guard = atom->nmax;
    memory->create(guardbuf, nmax_guard, guard_cols, "sphcast/wall:guard");
    for (int j = 0; j < nmax_guard; j++)
      for (int k = 0; k < guard_cols; k++) guardbuf[j][k] = 0.0;
  }
  // per fluid particle (owned; ghosts too with newton, for the reverse communication): the
  // nearest surface wall particle within 0.75 dx (flag, squared distance, height s above its
  // plane, normal) and how many surface wall particles within 1.25 dx have it above theirs.
  // guardbuf is all zero between steps: the rows written (gtouched_) are cleared at the end.
  const int nclear = newton ? nall : nlocal;
  const double rn2 = 0.5625 * guard_dx * guard_dx, rc2 = 1.5625 * guard_dx * guard_dx;
  const double smin = guard_frac * guard_dx;
  gtouched_.clear();
  const size_t np = gw_.size();
  for (size_t p = 0; p < np; p++) {
    const int b = gw_[p], j = gf_[p];
    if (j >= nclear) continue;
    const double d[3] = {x[j][0] - x[b][0], x[j][1] - x[b][1], x[j][2] - x[b][2]};
    const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (r2 >= rc2 || surf[b] == 0.0) continue;
    const double *n = normal[b];
    const double sj = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    double *gb = guardbuf[j];
    const int fresh = gb[0] == 0.0 && gb[1] == 0.0 && (!guard_corners || gb[7] == 0.0);
    int touched = 0;
    if (surf[b] == 2.0 && (gb[7] == 0.0 || sj < gb[8])) {    // surf is 2 only with corners
      // of the concave corners' surface wall particles within 1.25 dx, the one f is lowest
      // below (or least above)
      gb[7] = 1.0;
      gb[8] = sj;
      for (int k = 0; k < 3; k++) gb[9 + k] = n[k];
      touched = 1;
    }
    if (sj >= smin) {
      gb[1] += 1.0;
      touched = 1;
    }
    if (r2 < rn2 && (gb[0] == 0.0 || r2 < gb[2])) {
      gb[0] = 1.0;
      gb[2] = r2;
      gb[3] = sj;
      for (int k = 0; k < 3; k++) gb[4 + k] = n[k];
      touched = 1;
    }
    if (fresh && touched) gtouched_.push_back(j);
  }
  // a correction needs a particle whose nearest surface wall particle has it below the
  // plane: on a step where no rank has one (nearly every step) nothing more is done
  int cand = 0, anycand = 0;
  for (const int j : gtouched_)
    if ((guardbuf[j][0] != 0.0 && guardbuf[j][3] < smin) ||
        (guard_corners && guardbuf[j][7] != 0.0 && guardbuf[j][8] < smin))
      cand = 1;
  MPI_Allreduce(&cand, &anycand, 1, MPI_INT, MPI_MAX, world);
  if (anycand) {
    if (newton) {
      rev_mode = REV_GUARD;
      comm->reverse_comm(this);    // unpack adds the rows it writes to gtouched_
      rev_mode = REV_SUMS;
    }

    // a particle below the plane of a concave corner's surface wall particle within 1.25 dx
    // goes back onto the plane it is lowest below; else a particle below the plane of its
    // nearest surface wall particle (within 0.75 dx), and of every other one within 1.25 dx
    // (not beside a convex edge, whose wall particles face two ways), onto the nearest one's
    double **v = atom->v;
    double **vest = atom->vest;
    const int *mask = atom->mask;
    bigint ncorr = 0;
    for (const int j : gtouched_) {
      if (j >= nlocal) continue;
      const double *gb = guardbuf[j];
      if (!(mask[j] & fluidbit)) continue;
      const double *n = gb + 4;
      double sj = gb[3];
      if (guard_corners && gb[7] != 0.0 && gb[8] < smin) {    // below a corner's plane
        n = gb + 9;
        sj = gb[8];
      } else if (gb[0] == 0.0 || gb[1] > 0.0) {
        continue;
      }
      for (int k = 0; k < 3; k++) x[j][k] += (smin - sj) * n[k];
      // no velocity into the wall (relative to a moving wall)
      const double vwn = vwall[0] * n[0] + vwall[1] * n[1] + vwall[2] * n[2];
      const double vn = v[j][0] * n[0] + v[j][1] * n[1] + v[j][2] * n[2];
      if (vn < vwn)
        for (int k = 0; k < 3; k++) v[j][k] -= (vn - vwn) * n[k];
      const double en = vest[j][0] * n[0] + vest[j][1] * n[1] + vest[j][2] * n[2];
      if (en < vwn)
        for (int k = 0; k < 3; k++) vest[j][k] -= (en - vwn) * n[k];
      ncorr++;
    }
    bigint all = 0;
    MPI_Allreduce(&ncorr, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    nguard += all;
    // the ghosts of a moved particle take its new position and velocity before any force
    if (all > 0) comm->forward_comm();
  }
  for (const int j : gtouched_)
    for (int k = 0; k < guard_cols; k++) guardbuf[j][k] = 0.0;
}
