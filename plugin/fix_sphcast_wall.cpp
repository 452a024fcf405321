/* ----------------------------------------------------------------------
   sphcast: fix sphcast/wall

   Dummy-particle wall of Song et al. (2019) section 1.4 (docs/model.md, the wall). Every step,
   before the forces, each wall particle b with fluid neighbours j gets
     P_b = sum_j V_j [P_j + rho_j (g - a_b).(x_b - x_j)] W_bj / sum_j V_j W_bj   (eq. 8)
   (Shepard-normalised; Taylor term after Adami, Hu & Adams 2012, eq. 27) and
   rho_b = rho0 ((P_b - pb)/B + 1)^(1/gamma). A wall particle without fluid neighbours keeps
   rho0. The fluid-wall pair terms (model paper: eqs. 6-7; model adami) are evaluated in
   pair sphcast's loop as a wall policy; this fix supplies P_b (through rho_b), the normals
   and, for no-slip, the extrapolated wall velocity 2 v_w - v~_b.

   The wall-fluid pairs are taken from the pair's half list once per neighbour-list build,
   so a step costs one pass over those pairs only. Between builds only the wall particles
   that have a fluid pair in the list (on this rank or, through the reverse communication,
   on another) are cleared and updated, and pair sphcast packs its per-particle records only
   for the fluid and those wall particles (pair_atoms()): a wall particle away from the fluid
   costs nothing between list builds.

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



/* ---------------------------------------------------------------------- */

FixSPHCastWall::FixSPHCastWall(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), model(MODEL_PAPER), noslip(0), approach(0), tension(0), normals_auto(1), moving(0),
    normal(nullptr), surf(nullptr), nmax_normal(0), sums(nullptr), vtilde(nullptr), nmax_step(0), normals_ready(0),
    comm_mode(COMM_STATE), pair(nullptr), in_setup(0), list_built(-1), full_step(1),
    guard(0), guard_frac(0.0), guard_corners(0), guard_dx(0.0), nguard(0), guard_cols(7), guardbuf(nullptr), nmax_guard(0), rev_mode(REV_SUMS), kgc(0), nsum(6), kgc_used(0), kgc_tried(0)
{
  const std::string cmd = "Fix sphcast/wall";
  if (narg < 4) utils::missing_cmd_args(FLERR, "fix sphcast/wall", error);
  if (!atom->rho_flag || !atom->vest_flag)
    error->all(FLERR, "Fix sphcast/wall requires atom_style sph (rho, drho, vest)");
  fluidgroup = group->find(arg[3]);
  if (fluidgroup < 0) error->all(FLERR, "Fix sphcast/wall: fluid group {} does not exist", arg[3]);
  fluidbit = group->bitmask[fluidgroup];
  if (fluidbit == groupbit)
    error->all(FLERR, "Fix sphcast/wall: the fluid group {} is the wall group", arg[3]);
  vwall[0] = vwall[1] = vwall[2] = 0.0;
  restart_global = 1;

  int iarg = 4;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key != "model" && key != "slip" && key != "normals" && key != "velocity" &&
        key != "continuity" && key != "guard" && key != "guard/corners" && key != "kgc" &&
        key != "tension")
      error->all(FLERR, "{}: unknown keyword {}", cmd, key);
    const int need = key == "velocity" ? 3 : 1;
    if (iarg + need >= narg) error->all(FLERR, "{}: keyword {} needs {} value(s)", cmd, key, need);
    const std::string val = arg[iarg + 1];
    if (key == "model") {
      if (val == "paper") model = MODEL_PAPER;
      else if (val == "adami") model = MODEL_ADAMI;
      else error->all(FLERR, "{}: unknown model {} (paper or adami)", cmd, val);
    } else if (key == "slip") {
      if (val == "free") noslip = 0;
      else if (val == "no") noslip = 1;
      else error->all(FLERR, "{}: unknown slip {} (free or no)", cmd, val);
    } else if (key == "continuity") {
      if (val == "normal") approach = 0;
      else if (val == "approach") approach = 1;
      else error->all(FLERR, "{}: unknown continuity {} (normal or approach)", cmd, val);
    } else if (key == "normals") {
      if (val == "auto") normals_auto = 1;
      else {
        normals_auto = 0;
        normals_name = utils::strmatch(val, "^d2_") ? val.substr(3) : val;
      }
    } else if (key == "guard") {
      if (val == "no") guard = 0;
      else if (val == "yes") {
        guard = 1;
        guard_frac = 0.0;
      } else {
        guard = 1;
        guard_frac = parse_number(error, cmd, key, val.c_str());
        if (guard_frac < 0.0 || guard_frac > 0.5)
          error->all(FLERR, "{}: guard {} must be no, yes or a fraction of the spacing in "
                            "[0, 0.5]", cmd, val);
      }
    } else if (key == "guard/corners") {
      guard_corners = sphcast::parse_yes_no(error, cmd, key, val.c_str());
    } else if (key == "tension") {
      tension = sphcast::parse_yes_no(error, cmd, key, val.c_str());
    } else if (key == "kgc") {
      kgc = sphcast::parse_yes_no(error, cmd, key, val.c_str());
    } else if (key == "velocity") {
      for (int k = 0; k < 3; k++) vwall[k] = parse_number(error, cmd, key, arg[iarg + 1 + k]);
      moving = (vwall[0] != 0.0 || vwall[1] != 0.0 || vwall[2] != 0.0);
    }
    iarg += 1 + need;
  }
  if (domain->dimension == 2 && vwall[2] != 0.0)
    error->all(FLERR, "{}: velocity vz {} must be 0 in 2D", cmd, vwall[2]);
  if (model == MODEL_ADAMI && approach)
    error->all(FLERR, "{}: continuity approach belongs to model paper", cmd);
  if (model == MODEL_PAPER && noslip)
    error->all(FLERR, "{}: slip no needs model adami (the paper's wall is free-slip)", cmd);
  if (guard_corners && !guard) error->all(FLERR, "{}: guard/corners yes needs guard", cmd);

  nsum = kgc ? NSUM_KGC : 6;
  comm_forward = 4;
  // the guard's rows: 7 values, 12 with guard/corners (the concave record)
  guard_cols = guard_corners ? GUARD_COLS : 7;
  comm_reverse = std::max(guard_cols, nsum);
  vector_flag = 1;    // f_ID[1]: guard corrections so far; [2]: kgc's share of the updates
  size_vector = 2;
  extvector = 0;
  global_freq = 1;
  peratom_flag = 1;    // the normals, for dumps: f_ID[1..3]
  size_peratom_cols = 3;
  peratom_freq = 1;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
}

/* ---------------------------------------------------------------------- */

FixSPHCastWall::~FixSPHCastWall()
{
  if (modify->get_fix_by_id(id)) atom->delete_callback(id, Atom::GROW);
  memory->destroy(normal);
  memory->destroy(surf);
  memory->destroy(sums);
  memory->destroy(vtilde);
  memory->destroy(guardbuf);
}

int FixSPHCastWall::setmask()
{
  int mask = PRE_FORCE;
  if (moving) mask |= INITIAL_INTEGRATE;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixSPHCastWall::init()
{
  pair = dynamic_cast<PairSPHCast *>(force->pair_match("sphcast", 1));
  if (!pair) error->all(FLERR, "Fix sphcast/wall requires pair_style sphcast");
  if (modify->get_fix_by_style("^sphcast/wall").size() > 1)
    error->all(FLERR, "Fix sphcast/wall: only one sphcast/wall fix is supported; put all wall "
                      "particles in one group");
  if (group->count(igroup) == 0) error->all(FLERR, "Fix sphcast/wall: wall group {} is empty",
                                            group->names[igroup]);

  // the wall must not be time integrated by fix sphcast/integrate
  for (auto &ifix : modify->get_fix_by_style("^sphcast/integrate")) {
    const int *mask = atom->mask;
    int overlap = 0, all;
    for (int i = 0; i < atom->nlocal; i++)
      if ((mask[i] & groupbit) && (mask[i] & ifix->groupbit)) overlap = 1;
    MPI_Allreduce(&overlap, &all, 1, MPI_INT, MPI_MAX, world);
    if (all)
      error->all(FLERR, "Fix sphcast/wall: wall group {} overlaps the group of fix {} {}",
                 group->names[igroup], ifix->id, ifix->style);
  }

  gravity_.find(modify);

  if (!normals_auto) {
    int flag, cols;
    const int idx = atom->find_custom(normals_name.c_str(), flag, cols);
    if (idx < 0 || flag != 1 || cols != 3)
      error->all(FLERR,
                 "Fix sphcast/wall: normals {} is not a per-atom vector of 3 (define it with "
                 "'fix ID all property/atom d2_{} 3')",
                 normals_name, normals_name);
  }
}

/* ---------------------------------------------------------------------- */

void FixSPHCastWall::setup_pre_force(int vflag)
{
  if (!normals_ready) {
    set_normals();
    if (guard) set_surface();
    normals_ready = 1;
  }
  list_built = -1;
  in_setup = 1;
  pre_force(vflag);
  in_setup = 0;
}

/* ----------------------------------------------------------------------
   move the wall at its constant velocity (only with the velocity keyword)
------------------------------------------------------------------------- */

void FixSPHCastWall::initial_integrate(int)
{
  double **x = atom->x;
  const int *mask = atom->mask;
  const double dt = update->dt;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit)
      for (int k = 0; k < 3; k++) x[i][k] += dt * vwall[k];
}

/* ---------------------------------------------------------------------- */

void FixSPHCastWall::pre_force(int)
{
  if (neighbor->lastcall != list_built) {
    build_pairs();
    comm_mode = COMM_NORMALS;
    comm->forward_comm(this, 4);
    list_built = neighbor->lastcall;
    full_step = 1;
  }
  if (in_setup) full_step = 1;
  grow_step_arrays();
  if (guard && !in_setup) guard_step();

  // wall velocity: v and vest of wall particles (owned and ghost). Nothing else changes them
  // between list builds (the wall is not time-integrated; ghosts are made at the builds).
  if (full_step) {
    double **v = atom->v;
    double **vest = atom->vest;
    const int *mask = atom->mask;
    const int nall = atom->nlocal + atom->nghost;
    for (int i = 0; i < nall; i++)
      if (mask[i] & groupbit)
        for (int k = 0; k < 3; k++) v[i][k] = vest[i][k] = vwall[k];
  }

  with_kernel(pair->model().kernel, domain->dimension, [&](auto k) {
    if (kgc) interpolate<decltype(k), true>();
    else interpolate<decltype(k), false>();
  });
}

/* ----------------------------------------------------------------------
   Shepard (CSPM) interpolation of eq. 8 over the wall-fluid pairs
------------------------------------------------------------------------- */

template <class Kernel, bool KGC> void FixSPHCastWall::interpolate()
{
  double **x = atom->x;
  double **vest = atom->vest;
  double *rho = atom->rho;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_pair;

  Kernel W;
  W.set_h(pair->h_global);
  // g of fix gravity (sphcast_gravity.h: the previous step's during a run, the last force
  // call's at setup)
  double g[3];
  gravity_.get(in_setup, g);

  // sums[.][5] counts the listed pairs (in support or not): after the reverse communication
  // of a full step it marks the owned wall particles with a fluid pair on any rank (active_).
  // Between builds only the entries that can be non-zero are cleared: the walls of this
  // rank's pairs (needed_, owned or ghost) and the active owned ones.
  const int nclear = newton ? nall : nlocal;
  if (full_step) {
    for (int i = 0; i < nclear; i++)
      for (int k = 0; k < nsum; k++) sums[i][k] = 0.0;
  } else {
    for (const int b : needed_)
      if (b < nclear)
        for (int k = 0; k < nsum; k++) sums[b][k] = 0.0;
    for (const int b : active_)
      for (int k = 0; k < nsum; k++) sums[b][k] = 0.0;
  }

  // volume, pressure, position and velocity of each fluid particle of these pairs, once per
  // step, packed in one record (the loop below reads one record per pair)
  const size_t nf = fneeded_.size();
  for (size_t c = 0; c < nf; c++) {
    const int j = fneeded_[c];
    const int tj = type[j];
    const TaitEOS eos{pair->rho0[tj], pair->B[tj], pair->gamma, pair->pb};
    FluidRec &fr = frec_[c];
    for (int k = 0; k < 3; k++) {
      fr.x[k] = x[j][k];
      fr.v[k] = vest[j][k];
    }
    fr.vol = (rmass ? rmass[j] : mass[tj]) / rho[j];
    fr.P = eos.pressure(rho[j]);
    fr.rho = rho[j];
  }

  // the sums per wall particle over its pairs (the ones within 2h)
  const double cut2 = 4.0 * pair->h_global * pair->h_global;
  [[maybe_unused]] const double ih = 1.0 / pair->h_global;
  const FluidRec *const fr = frec_.data();
  const int *const wfl = wfl_.data();
  const size_t nw = needed_.size();
  constexpr int CHUNK = 64;
  alignas(64) int cb[CHUNK];
  alignas(64) double r2b[CHUNK];
  for (size_t u = 0; u < nw; u++) {
    const int b = needed_[u];
    if (!newton && b >= nlocal) continue;
    const double xb0 = x[b][0], xb1 = x[b][1], xb2 = x[b][2];
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
    // kgc: the moments for the linear fit, offsets e = x_j - x_b in units of h
    [[maybe_unused]] double m1[3] = {0.0, 0.0, 0.0}, m2[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
                            mq[3] = {0.0, 0.0, 0.0};
    const int q1 = wstart_[u + 1];
    for (int q0 = wstart_[u]; q0 < q1; q0 += CHUNK) {
      // pass 1: the pairs inside the support (about a third of the listed ones: the rest are
      // in the skin), compacted without a branch
      const int qe = std::min(q1, q0 + CHUNK);
      int n = 0;
      for (int q = q0; q < qe; q++) {
        const int c = wfl[q];
        const FluidRec &f = fr[c];
        const double d0 = xb0 - f.x[0], d1 = xb1 - f.x[1], d2 = xb2 - f.x[2];
        const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
        cb[n] = c;
        r2b[n] = r2;
        n += r2 < cut2;
      }
      // pass 2: their terms, in list order
      for (int k = 0; k < n; k++) {
        const FluidRec &f = fr[cb[k]];
        const double w = W.w(std::sqrt(r2b[k]));
        if (w == 0.0) continue;
        const double d[3] = {xb0 - f.x[0], xb1 - f.x[1], xb2 - f.x[2]};
        const double Vw = f.vol * w;
        const double Pbj = f.P + f.rho * (g[0] * d[0] + g[1] * d[1] + g[2] * d[2]);
        s0 += Vw;
        s1 += Vw * Pbj;
        s2 += Vw * f.v[0];
        s3 += Vw * f.v[1];
        s4 += Vw * f.v[2];
        if constexpr (KGC) {
          const double e0 = -d[0] * ih, e1 = -d[1] * ih, e2 = -d[2] * ih;
          m1[0] += Vw * e0;
          m1[1] += Vw * e1;
          m1[2] += Vw * e2;
          m2[0] += Vw * e0 * e0;
          m2[1] += Vw * e0 * e1;
          m2[2] += Vw * e0 * e2;
          m2[3] += Vw * e1 * e1;
          m2[4] += Vw * e1 * e2;
          m2[5] += Vw * e2 * e2;
          mq[0] += Vw * Pbj * e0;
          mq[1] += Vw * Pbj * e1;
          mq[2] += Vw * Pbj * e2;
        }
      }
    }
    double *sb = sums[b];
    sb[0] = s0;
    sb[1] = s1;
    sb[2] = s2;
    sb[3] = s3;
    sb[4] = s4;
    sb[5] = (double) (q1 - wstart_[u]);    // listed pairs, in support or not
    if constexpr (KGC) {
      for (int k = 0; k < 3; k++) sb[6 + k] = m1[k];
      for (int k = 0; k < 6; k++) sb[9 + k] = m2[k];
      for (int k = 0; k < 3; k++) sb[15 + k] = mq[k];
    }
  }
  if (newton) comm->reverse_comm(this);

  if (full_step) {
    active_.clear();
    for (int b = 0; b < nlocal; b++)
      if ((mask[b] & groupbit) && sums[b][5] > 0.0) active_.push_back(b);
  }
  // a full step sets every owned wall particle (those without a fluid pair to rho0 and v_w,
  // which they keep until the next build); the steps between, the active ones only
  const int nupdate = full_step ? nlocal : (int) active_.size();
  for (int u = 0; u < nupdate; u++) {
    const int b = full_step ? u : active_[u];
    if (!(mask[b] & groupbit)) continue;
    const int tb = type[b];
    const TaitEOS eos{pair->rho0[tb], pair->B[tb], pair->gamma, pair->pb};
    if (sums[b][0] > 0.0) {
      double Pb = sums[b][1] / sums[b][0];    // Shepard
      if constexpr (KGC) Pb = linear_fit(sums[b], Pb);
      Pb = std::max(Pb, eos.pb);    // no wall suction
      // inverse EOS, kept finite under strong tension
      const double base = std::max((Pb - eos.pb) / eos.B + 1.0, 1.0e-3);
      rho[b] = eos.rho0 * std::pow(base, 1.0 / eos.gamma);
      for (int k = 0; k < 3; k++) vtilde[b][k] = 2.0 * vwall[k] - sums[b][2 + k] / sums[b][0];
    } else {
      rho[b] = eos.rho0;
      for (int k = 0; k < 3; k++) vtilde[b][k] = vwall[k];
    }
  }
  full_step = 0;
  comm_mode = COMM_STATE;
  comm->forward_comm(this, 4);
}

/* ----------------------------------------------------------------------
   kgc yes: P_b from the first-order (linear) weighted least-squares fit of the fluid
   values Q_j = P_j + rho_j g.(x_b - x_j) around x_b, the first-order CSPM:
     [ S     m^T ] [ a ]   [ S_Q   ]      S = sum V W, m = sum V W e, M2 = sum V W e e^T,
     [ m     M2  ] [ c ] = [ sum V W Q e ] e = (x_j - x_b) / h;  P_b = a
   exact for a linear Q. Where the fluid does not surround the wall particle enough to fix
   a gradient (the matrix, divided by S, has an eigenvalue below KGC_MIN: a wall particle
   with a row of fluid or fewer) or the fluid fills less than KGC_SMIN of its kernel
   (sum V W) it keeps the Shepard value. A wall particle sees fluid on one side only, so the
   fit extrapolates and its matrix is never far from singular: for the first layer under a
   fluid lattice, eigenvalues of 0.003-0.02 were measured (2D, h = 1.2 dx).
------------------------------------------------------------------------- */

double FixSPHCastWall::linear_fit(const double *sb, const double shepard)
{
  const double S = sb[0];
  const int dim = domain->dimension;
  kgc_tried++;
  if (S < KGC_SMIN) return shepard;
  if (dim == 3) {
    Eigen::Matrix4d A;
    A << S, sb[6], sb[7], sb[8], sb[6], sb[9], sb[10], sb[11], sb[7], sb[10], sb[12], sb[13],
        sb[8], sb[11], sb[13], sb[14];
    const Eigen::Matrix4d An = A / S;
    const double lmin =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(An, Eigen::EigenvaluesOnly).eigenvalues()(0);
    if (!(lmin > KGC_MIN)) return shepard;
    const Eigen::Vector4d rhs(sb[1], sb[15], sb[16], sb[17]);
    kgc_used++;
    return A.ldlt().solve(rhs)(0);
  }
  Eigen::Matrix3d A;
  A << S, sb[6], sb[7], sb[6], sb[9], sb[10], sb[7], sb[10], sb[12];
  const Eigen::Matrix3d An = A / S;
  const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>()
                          .computeDirect(An, Eigen::EigenvaluesOnly)
                          .eigenvalues()(0);
  if (!(lmin > KGC_MIN)) return shepard;
  const Eigen::Vector3d rhs(sb[1], sb[15], sb[16]);
  kgc_used++;
  return A.ldlt().solve(rhs)(0);
}

double FixSPHCastWall::compute_vector(int n)
{
  if (n == 0) return (double) nguard;
  // kgc yes: the fraction of the wall-particle pressure updates so far (those with fluid in
  // the support) that came from the linear fit, the rest being Shepard's
  bigint mine[2] = {kgc_used, kgc_tried}, all[2] = {0, 0};
  MPI_Allreduce(mine, all, 2, MPI_LMP_BIGINT, MPI_SUM, world);
  return all[1] > 0 ? (double) all[0] / (double) all[1] : 0.0;
}

/* ----------------------------------------------------------------------
   the wall-fluid pairs of the pair style's half list (after each neighbour build)
------------------------------------------------------------------------- */

void FixSPHCastWall::build_pairs()
{
  pw_.clear();
  pf_.clear();
  NeighList *list = pair->list;
  if (!list) error->all(FLERR, "Fix sphcast/wall: pair sphcast has no neighbour list yet");
  const int *mask = atom->mask;
  int wallwall = 0;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    const bool iw = mask[i] & groupbit, ifl = mask[i] & fluidbit;
    if (!iw && !ifl) continue;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const bool jw = mask[j] & groupbit;
      if (iw && jw) {
        wallwall = 1;
        continue;
      }
      if (iw && (mask[j] & fluidbit)) {
        pw_.push_back(i);
        pf_.push_back(j);
      } else if (jw && ifl) {
        pw_.push_back(j);
        pf_.push_back(i);
      }
    }
  }
  // the wall particles of these pairs, and the atoms whose pair records pair sphcast needs:
  // every atom outside the wall group and those wall particles, in index order
  const int nall = atom->nlocal + atom->nghost;
  mark_.assign(nall, 0);
  for (const int b : pw_) mark_[b] |= 1;    // a wall particle of a pair
  for (const int j : pf_) mark_[j] |= 2;    // a fluid particle of a pair
  needed_.clear();
  fneeded_.clear();
  pidx_.clear();
  for (int i = 0; i < nall; i++) {
    if (mark_[i] & 1) needed_.push_back(i);
    if (mark_[i] & 2) fneeded_.push_back(i);
    if ((mark_[i] & 1) || !(mask[i] & groupbit)) pidx_.push_back(i);
  }

  // the pairs grouped by wall particle (a counting sort, stable: each wall's pairs keep the
  // list order, so its sums add up in the same order as a pass over pw_ would)
  std::vector<int> &widx = widx_;
  widx.assign(nall, -1);
  fidx_.assign(nall, -1);
  for (size_t u = 0; u < needed_.size(); u++) widx[needed_[u]] = (int) u;
  for (size_t c = 0; c < fneeded_.size(); c++) fidx_[fneeded_[c]] = (int) c;
  wstart_.assign(needed_.size() + 1, 0);
  for (const int b : pw_) wstart_[widx[b] + 1]++;
  for (size_t u = 0; u < needed_.size(); u++) wstart_[u + 1] += wstart_[u];
  wfl_.resize(pw_.size());
  {
    std::vector<int> fill(wstart_.begin(), wstart_.end() - 1);
    for (size_t p = 0; p < pw_.size(); p++) wfl_[fill[widx[pw_[p]]]++] = fidx_[pf_[p]];
  }
  frec_.resize(fneeded_.size());

  // guard: only pairs with a surface wall particle that are within 1.25 dx + skin now can
  // come within 1.25 dx before the next build (between builds no atom moves more than half
  // the skin from where it was at the build, or LAMMPS builds again)
  gw_.clear();
  gf_.clear();
  if (guard) {
    double **x = atom->x;
    const double rg = 1.25 * guard_dx + neighbor->skin;
    const double rg2 = rg * rg * (1.0 + 1.0e-12);
    for (size_t p = 0; p < pw_.size(); p++) {
      const int b = pw_[p], j = pf_[p];
      if (surf[b] == 0.0) continue;
      const double d[3] = {x[j][0] - x[b][0], x[j][1] - x[b][1], x[j][2] - x[b][2]};
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] >= rg2) continue;
      gw_.push_back(b);
      gf_.push_back(j);
    }
  }

  int any;
  MPI_Allreduce(&wallwall, &any, 1, MPI_INT, MPI_MAX, world);
  if (any)
    error->all(FLERR,
               "Fix sphcast/wall: wall-wall pairs are in the neighbour list; exclude them with "
               "'neigh_modify exclude group {} {}'",
               group->names[igroup], group->names[igroup]);
}

/* ---------------------------------------------------------------------- */

void *FixSPHCastWall::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "wall/model") == 0) return (void *) &model;
  if (strcmp(str, "wall/noslip") == 0) return (void *) &noslip;
  if (strcmp(str, "wall/approach") == 0) return (void *) &approach;
  if (strcmp(str, "wall/tension") == 0) return (void *) &tension;
  dim = 2;
  if (strcmp(str, "wall/normal") == 0) return (void *) normal;
  if (strcmp(str, "wall/vtilde") == 0) return (void *) vtilde;
  return nullptr;
}

/* ----------------------------------------------------------------------
   restart: the g of the last force call (normals are recomputed or re-read at setup)
------------------------------------------------------------------------- */

void FixSPHCastWall::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[sphcast::GravityTracker::NPACK];
    gravity_.pack(list);
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), sphcast::GravityTracker::NPACK, fp);
  }
}

void FixSPHCastWall::restart(char *buf)
{
  gravity_.unpack((const double *) buf);
}

/* ---------------------------------------------------------------------- */

void FixSPHCastWall::grow_step_arrays()
{
  if (atom->nmax > nmax_step) {
    nmax_step = atom->nmax;
    memory->destroy(sums);
    memory->destroy(vtilde);
    memory->create(sums, nmax_step, nsum, "sphcast/wall:sums");
    memory->create(vtilde, nmax_step, 3, "sphcast/wall:vtilde");
    for (int i = 0; i < nmax_step; i++) vtilde[i][0] = vtilde[i][1] = vtilde[i][2] = 0.0;
  }
}

void FixSPHCastWall::grow_arrays(int nmax)
{
  const int old = nmax_normal;
  memory->grow(normal, nmax, 3, "sphcast/wall:normal");
  memory->grow(surf, nmax, "sphcast/wall:surf");
  for (int i = old; i < nmax; i++) {
    normal[i][0] = normal[i][1] = normal[i][2] = 0.0;
    surf[i] = 1.0;
  }
  nmax_normal = nmax;
  array_atom = normal;
}

void FixSPHCastWall::copy_arrays(int i, int j, int)
{
  for (int k = 0; k < 3; k++) normal[j][k] = normal[i][k];
  surf[j] = surf[i];
}

int FixSPHCastWall::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < 3; k++) buf[k] = normal[i][k];
  buf[3] = surf[i];
  return 4;
}

int FixSPHCastWall::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < 3; k++) normal[nlocal][k] = buf[k];
  surf[nlocal] = buf[3];
  return 4;
}

int FixSPHCastWall::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  int m = 0;
  if (comm_mode == COMM_NORMALS) {
    for (int k = 0; k < n; k++) {
      for (int c = 0; c < 3; c++) buf[m++] = normal[list[k]][c];
      buf[m++] = surf[list[k]];
    }
  } else {
    const double *rho = atom->rho;
    for (int k = 0; k < n; k++) {
      const int j = list[k];
      buf[m++] = rho[j];
      for (int c = 0; c < 3; c++) buf[m++] = vtilde[j][c];
    }
  }
  return m;
}

void FixSPHCastWall::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  if (comm_mode == COMM_NORMALS) {
    for (int i = first; i < first + n; i++) {
      for (int c = 0; c < 3; c++) normal[i][c] = buf[m++];
      surf[i] = buf[m++];
    }
  } else {
    double *rho = atom->rho;
    const int *mask = atom->mask;
    for (int i = first; i < first + n; i++) {
      const double r = buf[m++];
      if (mask[i] & groupbit) rho[i] = r;
      for (int c = 0; c < 3; c++) vtilde[i][c] = buf[m++];
    }
  }
}

int FixSPHCastWall::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  if (rev_mode == REV_GUARD) {
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < guard_cols; k++) buf[m++] = guardbuf[i][k];
    return m;
  }
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < nsum; k++) buf[m++] = sums[i][k];
  return m;
}

void FixSPHCastWall::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  if (rev_mode == REV_GUARD) {    // the vetoes add up; the nearer wall particle wins
    const bool corners = guard_corners != 0;    // rows of 12 values, else of 7
    for (int i = 0; i < n; i++, m += guard_cols) {
      double *gb = guardbuf[list[i]];
      const double *bb = buf + m;
      if (bb[0] == 0.0 && bb[1] == 0.0 && !(corners && bb[7] != 0.0))
        continue;    // nothing near it there
      if (gb[0] == 0.0 && gb[1] == 0.0 && !(corners && gb[7] != 0.0))
        gtouched_.push_back(list[i]);
      gb[1] += bb[1];
      if (corners && bb[7] != 0.0 && (gb[7] == 0.0 || bb[8] < gb[8]))    // most violated wins
        for (int k = 7; k < GUARD_COLS; k++) gb[k] = bb[k];
      if (bb[0] == 0.0 || (gb[0] != 0.0 && gb[2] <= bb[2])) continue;
      gb[0] = 1.0;
      for (int k = 2; k < 7; k++) gb[k] = bb[k];
    }
    return;
  }
  for (int i = 0; i < n; i++)
    for (int k = 0; k < nsum; k++) sums[list[i]][k] += buf[m++];
}

double FixSPHCastWall::memory_usage()
{
  return (double) atom->nmax * 4 * sizeof(double) + (double) nmax_step * 9 * sizeof(double) +
      (double) nmax_guard * guard_cols * sizeof(double) +
      (double) (pw_.capacity() + pf_.capacity() + needed_.capacity() + active_.capacity() +
                fneeded_.capacity() + pidx_.capacity() + widx_.capacity() +
                wstart_.capacity() + wfl_.capacity() + fidx_.capacity() + gw_.capacity() +
                gf_.capacity()) *
      sizeof(int) +
      (double) frec_.capacity() * sizeof(FluidRec) + (double) mark_.capacity();
}

/* ----------------------------------------------------------------------
   the atoms (owned and ghost, index order) whose per-particle records pair sphcast needs
   this step: all atoms outside the wall group and the wall particles with a fluid pair in
   its list; nullptr when that list has been rebuilt since (the pair then packs every atom)
------------------------------------------------------------------------- */

const std::vector<int> *FixSPHCastWall::pair_atoms() const
{
  if (list_built < 0 || list_built != neighbor->lastcall) return nullptr;
  if ((int) mark_.size() != atom->nlocal + atom->nghost) return nullptr;
  return &pidx_;
}
