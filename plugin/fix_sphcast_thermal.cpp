/* ----------------------------------------------------------------------
   sphcast: fix sphcast/thermal

   Temperature of the metal as an enthalpy per unit mass H (sphcast_thermal.h: the latent
   heat L released linearly between liquidus and solidus), evolved once every N steps by
     m_i dH_i/dt = sum_j 2 k V_i V_j (T_j - T_i) (-F_ij)                 conduction
                 - sum_b htc (T_i - T_w) a_ib                           mould (wall htc)
   with F = (1/r) dW/dr of pair sphcast's kernel (Brookshaw 1985; Cleary & Monaghan 1999,
   J. Comput. Phys. 148:227, with the harmonic mean 4 k_i k_j/(k_i+k_j) = 2 k for one k),
   V = m/rho, and the interface area a_ib = V0_i V0_b W_ib / Lambda (V0 = m/rho0) of a
   metal-wall pair, Lambda the flat-lattice sum that makes a plane lattice wall of area A
   take exactly htc A (T - T_w). `wall GROUP Tw perfect` instead conducts into the wall
   particles at the image temperature 2 Tw - T~_b (a Dirichlet boundary on the interface,
   the chill of perfect contact).
   The solid fraction fs(H) raises the viscosity by an extra laminar (Morris 1997) term with
   mu_i (r(fs_i) - 1), r the Krieger-Dougherty factor, and particles with fs >= stop are held
   (v = vest = f = 0). The pairs are those of pair sphcast's half list: the fix adds no
   neighbour list, and without the fix nothing of this runs.
------------------------------------------------------------------------- */

#include "fix_sphcast_thermal.h"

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
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "variable.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace sphcast;

static const char *const CMD = "Fix sphcast/thermal";
enum { REV_HEAT = 1, REV_FORCE = 3 };

/* ---------------------------------------------------------------------- */

FixSPHCastThermal::FixSPHCastThermal(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), T0(700.0), init_done(0), k(90.0), wall_mode(WALL_NONE), wallgroup(-1),
    wallbit(0), Twall(0.0), htc(0.0), stop_on(1), visc_on(1), dx_user(0.0), dx(0.0),
    area_norm(0.0), H(nullptr), out(nullptr), acc(nullptr), nmax_acc(0), comm_mode(REV_HEAT),
    elapsed(0.0), q_now(0.0), q_total(0.0), any_mush(0), vec_step(-1), pair(nullptr), kernel(sphcast::KernelKind::CUBIC),
    dim(3)
{
  if (!atom->rho_flag || !atom->vest_flag)
    error->all(FLERR, "{} requires atom_style sph (rho, drho, vest)", CMD);
  enth.cp = 1100.0;
  enth.L = 3.89e5;
  enth.Tl = 615.0;
  enth.Ts = 555.0;
  mush.fs_max = 0.5;
  mush.cap = 100.0;

  const std::string cmd = CMD;
  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    int need;
    if (key == "pour" || key == "init" || key == "k" || key == "cp" || key == "latent" ||
        key == "liquidus" || key == "solidus" || key == "stop" || key == "every" || key == "dx")
      need = 1;
    else if (key == "wall") need = 3;
    else if (key == "viscosity") need = (iarg + 1 < narg && strcmp(arg[iarg + 1], "kd") == 0) ? 2 : 1;
    else error->all(FLERR, "{}: unknown keyword {}", cmd, key);
    if (iarg + need >= narg) error->all(FLERR, "{}: keyword {} needs {} value(s)", cmd, key, need);
    const char *val = arg[iarg + 1];
    if (key == "pour") {
      T0 = parse_number(error, cmd, key, val);
    } else if (key == "init") {
      if (!utils::strmatch(val, "^v_") || strlen(val) < 3)
        error->all(FLERR, "{}: init {} is not an atom-style variable v_name", cmd, val);
      init_var = val + 2;
    } else if (key == "k") {
      k = parse_number(error, cmd, key, val);
      if (!(k > 0.0)) error->all(FLERR, "{}: k {} must be > 0", cmd, val);
    } else if (key == "cp") {
      enth.cp = parse_number(error, cmd, key, val);
      if (!(enth.cp > 0.0)) error->all(FLERR, "{}: cp {} must be > 0", cmd, val);
    } else if (key == "latent") {
      enth.L = parse_number(error, cmd, key, val);
      if (!(enth.L >= 0.0)) error->all(FLERR, "{}: latent {} must be >= 0", cmd, val);
    } else if (key == "liquidus") {
      enth.Tl = parse_number(error, cmd, key, val);
    } else if (key == "solidus") {
      enth.Ts = parse_number(error, cmd, key, val);
    } else if (key == "stop") {
      if (strcmp(val, "none") == 0) {
        stop_on = 0;
        mush.fs_max = 1.0;
      } else {
        stop_on = 1;
        mush.fs_max = parse_number(error, cmd, key, val);
        if (!(mush.fs_max > 0.0 && mush.fs_max <= 1.0))
          error->all(FLERR, "{}: stop {} must be in (0,1] or none", cmd, val);
      }
    } else if (key == "viscosity") {
      if (strcmp(val, "none") == 0) visc_on = 0;
      else if (strcmp(val, "kd") == 0) {
        visc_on = 1;
        mush.cap = parse_number(error, cmd, "viscosity kd", arg[iarg + 2]);
        if (!(mush.cap >= 1.0))
          error->all(FLERR, "{}: viscosity kd {} must be >= 1", cmd, arg[iarg + 2]);
      } else error->all(FLERR, "{}: unknown viscosity {} (kd CAP or none)", cmd, val);
    } else if (key == "every") {
      nevery = parse_int(error, cmd, key, val);
      if (nevery < 1) error->all(FLERR, "{}: every {} must be >= 1", cmd, val);
    } else if (key == "dx") {
      dx_user = parse_number(error, cmd, key, val);
      if (!(dx_user > 0.0)) error->all(FLERR, "{}: dx {} must be > 0", cmd, val);
    } else if (key == "wall") {
      wall_name = val;
      wallgroup = group->find(wall_name);
      if (wallgroup < 0) error->all(FLERR, "{}: wall group {} does not exist", cmd, wall_name);
      if (wallgroup == igroup)
        error->all(FLERR, "{}: the wall group {} is the metal group", cmd, wall_name);
      wallbit = group->bitmask[wallgroup];
      Twall = parse_number(error, cmd, "wall temperature", arg[iarg + 2]);
      if (strcmp(arg[iarg + 3], "perfect") == 0) {
        wall_mode = WALL_PERFECT;
      } else {
        wall_mode = WALL_HTC;
        htc = parse_number(error, cmd, "wall htc", arg[iarg + 3]);
        if (!(htc > 0.0))
          error->all(FLERR, "{}: wall htc {} must be > 0 (or perfect)", cmd, arg[iarg + 3]);
      }
    }
    iarg += 1 + need;
  }
  if (enth.Tl < enth.Ts)
    error->all(FLERR, "{}: liquidus {} is below solidus {}", cmd, enth.Tl, enth.Ts);

  dim = domain->dimension;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;    // atoms created later (fix sphcast/inlet) get the pour temperature
  peratom_flag = 1;        // f_ID[1] T, f_ID[2] fs
  size_peratom_cols = 2;
  peratom_freq = 1;
  vector_flag = 1;
  size_vector = 9;
  global_freq = 1;
  extvector = 1;
  extlist = new int[9]{0, 0, 0, 0, 0, 0, 1, 1, 1};
  comm_forward = 1;
  comm_reverse = 3;
  std::fill(vec, vec + 9, 0.0);

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

/* ---------------------------------------------------------------------- */

FixSPHCastThermal::~FixSPHCastThermal()
{
  if (modify->get_fix_by_id(id)) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
  }
  memory->destroy(H);
  memory->destroy(out);
  memory->destroy(acc);
  delete[] extlist;
}

int FixSPHCastThermal::setmask()
{
  return POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixSPHCastThermal::init()
{
  pair = dynamic_cast<PairSPHCast *>(force->pair_match("sphcast", 1));
  if (!pair) error->all(FLERR, "{} requires pair_style sphcast", CMD);
  if (modify->get_fix_by_style("^sphcast/thermal").size() > 1)
    error->all(FLERR, "{}: only one sphcast/thermal fix is supported", CMD);
  kernel = pair->model().kernel;
  const double h = pair->h_global;

  if (wall_mode != WALL_NONE) {
    wallgroup = group->find(wall_name);
    if (wallgroup < 0) error->all(FLERR, "{}: wall group {} does not exist", CMD, wall_name);
    wallbit = group->bitmask[wallgroup];
    int overlap = 0, all;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & groupbit) && (atom->mask[i] & wallbit)) overlap = 1;
    MPI_Allreduce(&overlap, &all, 1, MPI_INT, MPI_MAX, world);
    if (all)
      error->all(FLERR, "{}: wall group {} overlaps the metal group {}", CMD, wall_name,
                 group->names[igroup]);
  }

  if (!init_var.empty() && !init_done) {
    const int ivar = input->variable->find(init_var.c_str());
    if (ivar < 0) error->all(FLERR, "{}: init variable {} does not exist", CMD, init_var);
    if (!input->variable->atomstyle(ivar))
      error->all(FLERR, "{}: init variable {} is not atom-style", CMD, init_var);
  }

  // lattice spacing of the wall-area weight: given, or that of the metal (or the wall)
  if (dx_user > 0.0) dx = dx_user;
  else {
    dx = mean_spacing(atom, groupbit, pair->rho0, dim, world, -1.0);
    if (dx < 0.0 && wall_mode != WALL_NONE)
      dx = mean_spacing(atom, wallbit, pair->rho0, dim, world, -1.0);
    if (dx < 0.0) dx = h / 1.2;    // no particles at all yet: the common h = 1.2 dx
  }
  area_norm = with_kernel(kernel, dim, [&](auto k) { return lattice_norm<decltype(k)>(h, dx); });

  if (stop_on) check_post_force_order();
  if (comm->me == 0 && wall_mode == WALL_HTC)
    utils::logmesg(lmp, "{}: interface area weight Lambda = {:.8g} (dx = {:.8g}, h = {:.8g})\n",
                   CMD, area_norm, dx, h);

  // explicit stability of the heat update (forward Euler): diffusion number and wall rate
  double rho_min = std::numeric_limits<double>::max();
  for (int t = 1; t <= atom->ntypes; t++) rho_min = std::min(rho_min, pair->rho0[t]);
  const double dth = update->dt * nevery;
  const double Dn = k * dth / (rho_min * enth.cp * h * h);
  if (Dn > 0.1 && comm->me == 0)
    error->warning(FLERR, "{}: diffusion number k dt N/(rho0 cp h^2) = {:.3g} above 0.1: the "
                   "explicit heat update may be unstable (reduce every or the time step)", CMD, Dn);
  if (wall_mode == WALL_HTC) {
    const double Bn = htc * dth / (rho_min * enth.cp * dx);
    if (Bn > 0.1 && comm->me == 0)
      error->warning(FLERR, "{}: wall number htc dt N/(rho0 cp dx) = {:.3g} above 0.1: the "
                     "explicit heat loss to the wall may be unstable", CMD, Bn);
  }
}

// held particles end the step with f = 0: no fix may add forces after this one
void FixSPHCastThermal::check_post_force_order()
{
  const auto &fixes = modify->get_fix_list();
  int me = -1;
  for (int i = 0; i < (int) fixes.size(); i++)
    if (fixes[i] == this) me = i;
  for (int i = me + 1; i < (int) fixes.size(); i++)
    if (modify->fmask[i] & POST_FORCE)
      error->all(FLERR, "{}: fix {} {} adds forces after this fix: define fix sphcast/thermal "
                 "after it (held particles must end the step without force)", CMD, fixes[i]->id,
                 fixes[i]->style);
}

/* ----------------------------------------------------------------------
   Lambda = dx^(d+1) sum over a plane lattice wall face of W: the pairs of metal rows
   z_f = (kf + 1/2) dx and wall rows z_w = -(kw + 1/2) dx at separation n dx (n of them for
   each n) and every lateral lattice offset. Then a flat lattice face of area A gives
   sum_i sum_b V_i V_b W_ib / Lambda = A exactly (V = dx^d).
------------------------------------------------------------------------- */

template <class Kernel> double FixSPHCastThermal::lattice_norm(double h, double d) const
{
  Kernel W;
  W.set_h(h);
  const int K = (int) std::ceil(2.0 * h / d) + 1;
  const int KB = dim == 3 ? K : 0;
  double s = 0.0;
  for (int n = 1; n * d < 2.0 * h; n++) {
    const double z = n * d;
    double lat = 0.0;
    for (int a = -K; a <= K; a++)
      for (int b = -KB; b <= KB; b++)
        lat += W.w(std::sqrt(z * z + (a * d) * (a * d) + (b * d) * (b * d)));
    s += n * lat;
  }
  return s * std::pow(d, dim + 1);
}

/* ---------------------------------------------------------------------- */

void FixSPHCastThermal::set_start_field()
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  if (!init_var.empty()) {
    const int ivar = input->variable->find(init_var.c_str());
    if (ivar < 0) error->all(FLERR, "{}: init variable {} does not exist", CMD, init_var);
    std::vector<double> t(nlocal > 0 ? nlocal : 1);
    input->variable->compute_atom(ivar, igroup, t.data(), 1, 0);
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) H[i] = enth.H(t[i]);
  } else {
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) H[i] = enth.H(T0);
  }
}

void FixSPHCastThermal::setup(int)
{
  if (!init_done) {
    set_start_field();
    init_done = 1;
  }
  update_out(atom->nlocal);
  double loc[2] = {0.0, 0.0}, glob[2];
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && out[i][1] > 0.0) loc[1] += 1.0;
  MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_SUM, world);
  any_mush = glob[1] > 0.0;
  vec_step = -1;
  mush_forces();    // the setup forces are the forces of the last step: the same mush terms
}

/* ---------------------------------------------------------------------- */

void FixSPHCastThermal::post_force(int)
{
  elapsed += update->dt;
  if (update->ntimestep % nevery == 0) {
    heat_step(elapsed);
    elapsed = 0.0;
  }
  mush_forces();
}

/* ---------------------------------------------------------------------- */

void FixSPHCastThermal::update_out(int n)
{
  for (int i = 0; i < n; i++) {
    out[i][0] = enth.T(H[i]);
    out[i][1] = enth.fs(H[i]);
  }
}

void FixSPHCastThermal::grow_acc(int ncols)
{
  const int nall = atom->nlocal + atom->nghost;
  if (atom->nmax > nmax_acc) {
    nmax_acc = atom->nmax;
    memory->destroy(acc);
    memory->create(acc, 3 * nmax_acc, "sphcast/thermal:acc");
  }
  std::fill(acc, acc + (size_t) ncols * nall, 0.0);
}

void FixSPHCastThermal::heat_step(double dt)
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  comm->forward_comm(this);
  if (wall_mode == WALL_PERFECT) {
    update_out(nall);
    image_temperatures();    // the wall particles' H: that of 2 Tw - T~_b
    comm->forward_comm(this);
  }
  update_out(nall);
  grow_acc(1);
  q_now = 0.0;

  with_kernel(kernel, dim, [&](auto k) {
    using K = decltype(k);
    if (wall_mode == WALL_HTC) heat_loop<K, WALL_HTC>();
    else if (wall_mode == WALL_PERFECT) heat_loop<K, WALL_PERFECT>();
    else heat_loop<K, WALL_NONE>();
  });
  if (force->newton_pair) {
    comm_mode = REV_HEAT;
    comm->reverse_comm(this, 1);
  }

  const int *mask = atom->mask;
  const int *type = atom->type;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  double loc[2] = {q_now, 0.0}, glob[2];
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    H[i] += dt * acc[i] / m;
    out[i][0] = enth.T(H[i]);
    out[i][1] = enth.fs(H[i]);
    if (out[i][1] > 0.0) loc[1] += 1.0;
  }
  MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_SUM, world);
  q_now = glob[0];
  q_total += q_now * dt;
  any_mush = glob[1] > 0.0;
  vec_step = -1;
}

/* ----------------------------------------------------------------------
   one pass over pair sphcast's half list: metal-metal conduction, metal-wall exchange
------------------------------------------------------------------------- */

template <class Kernel, int WALL> void FixSPHCastThermal::heat_loop()
{
  // pack what a pair reads of each particle (owned + ghost) into one cache line
  double **x = atom->x;
  const double *rho = atom->rho;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_pair;
  const double *rho0 = pair->rho0;
  NeighList *list = pair->list;
  if (!list) error->all(FLERR, "{}: pair sphcast has no neighbour list yet", CMD);
  pk_.resize(nall);
  for (int i = 0; i < nall; i++) {
    HeatPart &p = pk_[i];
    p.x[0] = x[i][0];
    p.x[1] = x[i][1];
    p.x[2] = x[i][2];
    p.T = out[i][0];
    const double m = rmass ? rmass[i] : mass[type[i]];
    p.V = m / rho[i];
    p.V0 = m / rho0[type[i]];
    p.kind = (mask[i] & groupbit) ? KIND_METAL
                                  : ((WALL != WALL_NONE && (mask[i] & wallbit)) ? KIND_WALL : KIND_OTHER);
  }
  const HeatPart *pk = pk_.data();

  Kernel W;
  const double h = pair->h_global;
  W.set_h(h);
  const double cutsq = 4.0 * h * h;
  const double two_k = 2.0 * k;
  const double htc_a = area_norm > 0.0 ? htc / area_norm : 0.0;
  double qwall = 0.0;

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const HeatPart &pi = pk[i];
    if (pi.kind == KIND_OTHER) continue;
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    double acci = 0.0;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const HeatPart &pj = pk[j];
      const int kind = pi.kind + pj.kind;    // 2: metal-metal, 5: metal-wall
      if (kind != 2 && (WALL == WALL_NONE || kind != 5)) continue;
      const double d0 = pi.x[0] - pj.x[0], d1 = pi.x[1] - pj.x[1], d2 = pi.x[2] - pj.x[2];
      const double rsq = d0 * d0 + d1 * d1 + d2 * d2;
      if (rsq >= cutsq) continue;
      const double r = std::sqrt(rsq);
      if (kind == 2) {
        // conduction, heat into i (W); F <= 0 so heat flows from hot to cold
        const double q = two_k * pi.V * pj.V * W.F(r) * (pi.T - pj.T);
        acci += q;
        if (newton || j < nlocal) acc[j] -= q;
        continue;
      }
      if constexpr (WALL != WALL_NONE) {
        const bool im = pi.kind == KIND_METAL;
        const HeatPart &pa = im ? pi : pj;    // metal a, wall b
        const HeatPart &pb = im ? pj : pi;
        double q;    // heat into the metal particle a (W)
        if constexpr (WALL == WALL_HTC) q = -htc_a * pa.V0 * pb.V0 * W.w(r) * (pa.T - Twall);
        else q = two_k * pa.V * pb.V0 * W.F(r) * (pa.T - pb.T);
        if (im) {
          acci += q;
          qwall -= q;
        } else if (newton || j < nlocal) {
          acc[j] += q;
          qwall -= q;
        }
      }
    }
    acc[i] += acci;
  }
  q_now += qwall;
}

/* ----------------------------------------------------------------------
   wall perfect: each wall particle b carries the image temperature
     T_b = 2 Tw - T~_b,   T~_b = sum_a V_a T_a W_ab / sum_a V_a W_ab   (metal a)
   the antisymmetric extrapolation of Adami, Hu & Adams (2012, J. Comput. Phys. 231:7057,
   eq. 23, there for the no-slip velocity), which puts T = Tw on the interface between the
   metal and the wall particles rather than on the first wall row. Stored as the wall
   particles' H (enthalpy of T_b), so that the ghosts get it with the forward comm of H.
------------------------------------------------------------------------- */

template <class Kernel> void FixSPHCastThermal::image_loop()
{
  double **x = atom->x;
  const double *rho = atom->rho;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_pair;
  NeighList *list = pair->list;
  if (!list) error->all(FLERR, "{}: pair sphcast has no neighbour list yet", CMD);
  Kernel W;
  const double h = pair->h_global;
  W.set_h(h);
  const double cutsq = 4.0 * h * h;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const bool im = mask[i] & groupbit, iw = mask[i] & wallbit;
    if (!im && !iw) continue;
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const bool jm = mask[j] & groupbit, jw = mask[j] & wallbit;
      if (!((im && jw) || (iw && jm))) continue;
      const int a = im ? i : j, b = im ? j : i;
      if (!newton && b >= nlocal) continue;
      const double d0 = x[i][0] - x[j][0], d1 = x[i][1] - x[j][1], d2 = x[i][2] - x[j][2];
      const double rsq = d0 * d0 + d1 * d1 + d2 * d2;
      if (rsq >= cutsq) continue;
      const double ma = rmass ? rmass[a] : mass[type[a]];
      const double vw = ma / rho[a] * W.w(std::sqrt(rsq));
      acc[2 * b] += vw;
      acc[2 * b + 1] += vw * out[a][0];
    }
  }
}

void FixSPHCastThermal::image_temperatures()
{
  grow_acc(2);
  with_kernel(kernel, dim, [&](auto k) { image_loop<decltype(k)>(); });
  if (force->newton_pair) {
    comm_mode = 2;
    comm->reverse_comm(this, 2);
  }
  const int *mask = atom->mask;
  for (int b = 0; b < atom->nlocal; b++)
    if (mask[b] & wallbit)
      H[b] = enth.H(acc[2 * b] > 0.0 ? 2.0 * Twall - acc[2 * b + 1] / acc[2 * b] : Twall);
}

/* ----------------------------------------------------------------------
   the mush: extra viscosity and the held particles (only once some metal is mushy)
------------------------------------------------------------------------- */

void FixSPHCastThermal::mush_forces()
{
  if (!any_mush || (!visc_on && !stop_on)) return;
  const int nlocal = atom->nlocal;
  if (visc_on) {
    comm->forward_comm(this);
    update_out(nlocal + atom->nghost);
    grow_acc(3);
    with_kernel(kernel, dim, [&](auto k) { visc_loop<decltype(k)>(); });
    if (force->newton_pair) {
      comm_mode = REV_FORCE;
      comm->reverse_comm(this, 3);
    }
    double **f = atom->f;
    const int *mask = atom->mask;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit)
        for (int c = 0; c < 3; c++) f[i][c] += acc[3 * i + c];
  }
  if (stop_on) {
    double **f = atom->f;
    double **v = atom->v;
    double **vest = atom->vest;
    const int *mask = atom->mask;
    for (int i = 0; i < nlocal; i++)
      if ((mask[i] & groupbit) && out[i][1] >= mush.fs_max)
        for (int c = 0; c < 3; c++) f[i][c] = v[i][c] = vest[i][c] = 0.0;
  }
}

/* Extra laminar viscosity of the mush: pair sphcast's laminar term (sphcast::LaminarViscosity,
   Morris, Fox & Zhu 1997): f_i += m_i m_j (mu'_i + mu'_j)/(rho0_i rho0_j) F_ij v_ij with
   mu' = mu (r(fs) - 1), between metal particles; pairs with no mush on either side skip.
   The densities are the types' rho0: the term is then the same at a run's setup (where
   fix sphcast/integrate has put rho(t) back) as in the step that computed those forces
   (with the predictor rho*), so a restart continues exactly. */
template <class Kernel> void FixSPHCastThermal::visc_loop()
{
  // pack each particle's position, velocity, m, 1/rho0 and mu' once (pow once per particle)
  double **x = atom->x;
  double **vest = atom->vest;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_pair;
  const double *mu = pair->mu;
  const double *rho0 = pair->rho0;
  NeighList *list = pair->list;
  vk_.resize(nall);
  for (int i = 0; i < nall; i++) {
    ViscPart &p = vk_[i];
    for (int c = 0; c < 3; c++) {
      p.x[c] = x[i][c];
      p.v[c] = vest[i][c];
    }
    p.m = rmass ? rmass[i] : mass[type[i]];
    p.irho0 = 1.0 / rho0[type[i]];
    p.mup = (mask[i] & groupbit) ? mu[type[i]] * (mush.ratio(out[i][1]) - 1.0) : 0.0;
    p.metal = (mask[i] & groupbit) ? 1 : 0;
  }
  const ViscPart *pk = vk_.data();

  Kernel W;
  const double h = pair->h_global;
  W.set_h(h);
  const double cutsq = 4.0 * h * h;
  const sphcast::LaminarViscosity visc;

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const ViscPart &pi = pk[i];
    if (!pi.metal) continue;
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    double fi[3] = {0.0, 0.0, 0.0};
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const ViscPart &pj = pk[j];
      if (!pj.metal || (pi.mup == 0.0 && pj.mup == 0.0)) continue;
      sphcast::PairGeom g;
      for (int c = 0; c < 3; c++) g.dx[c] = pi.x[c] - pj.x[c];
      g.rsq = g.dx[0] * g.dx[0] + g.dx[1] * g.dx[1] + g.dx[2] * g.dx[2];
      if (g.rsq >= cutsq) continue;
      g.r = std::sqrt(g.rsq);
      g.F = W.F(g.r);
      double fx = 0.0, fv = 0.0;
      visc.add(g, nullptr, pi.mup, pj.mup, pi.irho0, pj.irho0, pi.m * pj.m, fx, fv);
      for (int c = 0; c < 3; c++) {
        const double fc = fv * (pi.v[c] - pj.v[c]);
        fi[c] += fc;
        if (newton || j < nlocal) acc[3 * j + c] -= fc;
      }
    }
    for (int c = 0; c < 3; c++) acc[3 * i + c] += fi[c];
  }
}

/* ----------------------------------------------------------------------
   global vector: mean T, min T, max T, max fs, mean fs (mass weighted), number held,
   heat flow to the mould (W), heat lost to the mould (J), enthalpy of the metal (J)
------------------------------------------------------------------------- */

double FixSPHCastThermal::compute_vector(int n)
{
  if (vec_step != update->ntimestep) {
    vec_step = update->ntimestep;
    const int *mask = atom->mask;
    const int *type = atom->type;
    const double *rmass = atom->rmass;
    const double *mass = atom->mass;
    double s[4] = {0.0, 0.0, 0.0, 0.0}, sg[4];    // sum m T, sum m fs, sum m, held
    double mx[3] = {-std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
                    0.0};    // -min T, max T, max fs
    double e = 0.0;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double m = rmass ? rmass[i] : mass[type[i]];
      s[0] += m * out[i][0];
      s[1] += m * out[i][1];
      s[2] += m;
      if (stop_on && out[i][1] >= mush.fs_max) s[3] += 1.0;
      mx[0] = std::max(mx[0], -out[i][0]);
      mx[1] = std::max(mx[1], out[i][0]);
      mx[2] = std::max(mx[2], out[i][1]);
      e += m * H[i];
    }
    double mxg[3], eg;
    MPI_Allreduce(s, sg, 4, MPI_DOUBLE, MPI_SUM, world);
    MPI_Allreduce(mx, mxg, 3, MPI_DOUBLE, MPI_MAX, world);
    MPI_Allreduce(&e, &eg, 1, MPI_DOUBLE, MPI_SUM, world);
    const bool empty = !(sg[2] > 0.0);
    vec[0] = empty ? 0.0 : sg[0] / sg[2];
    vec[1] = empty ? 0.0 : -mxg[0];
    vec[2] = empty ? 0.0 : mxg[1];
    vec[3] = mxg[2];
    vec[4] = empty ? 0.0 : sg[1] / sg[2];
    vec[5] = sg[3];
    vec[6] = q_now;
    vec[7] = q_total;
    vec[8] = eg;
  }
  return vec[n];
}

/* ----------------------------------------------------------------------
   per-atom H migrates with its atom; T and fs follow from it
------------------------------------------------------------------------- */

void FixSPHCastThermal::grow_arrays(int nmax)
{
  memory->grow(H, nmax, "sphcast/thermal:H");
  memory->grow(out, nmax, 2, "sphcast/thermal:out");
  array_atom = out;
}

void FixSPHCastThermal::copy_arrays(int i, int j, int)
{
  H[j] = H[i];
  out[j][0] = out[i][0];
  out[j][1] = out[i][1];
}

void FixSPHCastThermal::set_arrays(int i)
{
  H[i] = enth.H(T0);
  out[i][0] = enth.T(H[i]);
  out[i][1] = enth.fs(H[i]);
}

int FixSPHCastThermal::pack_exchange(int i, double *buf)
{
  buf[0] = H[i];
  return 1;
}

int FixSPHCastThermal::unpack_exchange(int nlocal, double *buf)
{
  H[nlocal] = buf[0];
  out[nlocal][0] = enth.T(H[nlocal]);
  out[nlocal][1] = enth.fs(H[nlocal]);
  return 1;
}

int FixSPHCastThermal::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  for (int k = 0; k < n; k++) buf[k] = H[list[k]];
  return n;
}

void FixSPHCastThermal::unpack_forward_comm(int n, int first, double *buf)
{
  for (int k = 0; k < n; k++) H[first + k] = buf[k];
}

int FixSPHCastThermal::pack_reverse_comm(int n, int first, double *buf)
{
  const int m = comm_mode;
  for (int k = 0; k < n * m; k++) buf[k] = acc[(size_t) first * m + k];
  return n * m;
}

void FixSPHCastThermal::unpack_reverse_comm(int n, int *list, double *buf)
{
  const int m = comm_mode;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < m; c++) acc[(size_t) list[k] * m + c] += buf[k * m + c];
}

/* ----------------------------------------------------------------------
   restart: H per atom; the start-field flag, the time since the last update and the heat
   lost to the mould (global)
------------------------------------------------------------------------- */

void FixSPHCastThermal::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[4] = {(double) init_done, elapsed, q_now, q_total};
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 4, fp);
  }
}

void FixSPHCastThermal::restart(char *buf)
{
  auto *list = (double *) buf;
  init_done = (int) list[0];
  elapsed = list[1];
  q_now = list[2];
  q_total = list[3];
}

int FixSPHCastThermal::pack_restart(int i, double *buf)
{
  buf[0] = 2;
  buf[1] = H[i];
  return 2;
}

void FixSPHCastThermal::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  H[nlocal] = extra[nlocal][m];
  out[nlocal][0] = enth.T(H[nlocal]);
  out[nlocal][1] = enth.fs(H[nlocal]);
}

double FixSPHCastThermal::memory_usage()
{
  return (double) atom->nmax * 3 * sizeof(double) + (double) nmax_acc * 3 * sizeof(double) +
      (double) pk_.capacity() * sizeof(HeatPart) + (double) vk_.capacity() * sizeof(ViscPart);
}
