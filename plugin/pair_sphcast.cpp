/* ----------------------------------------------------------------------
   sphcast: pair_style sphcast

   Weakly compressible SPH after Song et al., Foundry Technology 40(3):249 (2019):
   continuity (eq. 1) into drho, the symmetric pressure term and the laminar (Morris)
   viscous term of the momentum equation (eq. 2), Tait EOS (eq. 3); opt-in Monaghan
   artificial viscosity and delta-SPH density diffusion (Molteni or Fourtakas), kernel
   gradient correction (kgc) and Monaghan's tensile correction.
   The hot loop is one template instance chosen once per compute() by
   (dimension, kernel, viscosity, shifting, wall, diffusion, corrections): 2 x 2 x 3 x 2 x 3 x
   3 x 4 = 864 instances. Unlike STYLE.md's eval<EVFLAG, NEWTON_PAIR>, the two LAMMPS flags
   are runtime values tested in the sums pass (the same value for every pair, so a perfectly
   predicted branch): templating them too would multiply the instances by 4 (3456), beyond
   what CI compiles in its time budget. docs/performance.md measures the base configuration
   against a build with only the base policies (cmake -DSPHCAST_BASE_ONLY=ON).
------------------------------------------------------------------------- */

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
#include "fix.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <algorithm>
#include <cstring>
#include <type_traits>
#include <variant>

#include <Eigen/Dense>

// pass 1 of the pair loop with AVX2 loads and an AVX-512VL compress-store when the build targets
// such a CPU (-march=native on one, see SPHCAST_NATIVE in CMakeLists.txt); same result
#if defined(__AVX512F__) && defined(__AVX512VL__) && !defined(SPHCAST_NO_INTRINSICS)
#define SPHCAST_AVX512 1
#include <immintrin.h>
#else
#define SPHCAST_AVX512 0
#endif

using namespace LAMMPS_NS;
using namespace sphcast;

// cmake -DSPHCAST_BASE_ONLY=ON: the dispatch compiles only the base policies (cubic kernel,
// laminar viscosity, Molteni diffusion, Adami walls, no shifting, no corrections), the
// reference against which docs/performance.md measures the cost of the compiled-in effects
#ifdef SPHCAST_BASE_ONLY
static constexpr bool BASE_ONLY = true;
#else
static constexpr bool BASE_ONLY = false;
#endif

/* ---------------------------------------------------------------------- */

PairSPHCast::PairSPHCast(LAMMPS *lmp) :
    Pair(lmp), rho0(nullptr), c0(nullptr), mu(nullptr), B(nullptr), gamma(7.0), pb(0.0),
    h_global(0.0), shift_on(0), shift_dx(0.0), shift_dx_ptr(nullptr), gradc(nullptr), packed_step(-1),
    kernel_kind(KERNEL_CUBIC), visc_kind(VISC_LAMINAR), visc_alpha(0.0), diff_kind(DIFF_MOLTENI),
    diff_delta(0.1), rho0_B(nullptr), hpair(nullptr), nmax_gradc(0), wallfix(nullptr), wallsrc(nullptr),
    wall_model(0), wall_noslip(0), wall_approach(0), wall_tension(0), wallbit(0)
{
  kgc_on = tensile_on = 0;
  tensile_n = 4;
  tensile_eps = 0.2;
  tensile_dx = 0.0;
  kgcm = nullptr;
  nmax_kgc = 0;
  kgc_ncorr = 0;
  comm_stage = COMM_SHIFT;
  restartinfo = 0;
  single_enable = 0;
  one_coeff = 0;
  manybody_flag = 0;
  comm_forward = 0;
  comm_reverse = 0;
}

/* ---------------------------------------------------------------------- */

PairSPHCast::~PairSPHCast()
{
  memory->destroy(gradc);
  delete[] kgcm;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(hpair);
    memory->destroy(rho0);
    memory->destroy(c0);
    memory->destroy(mu);
    memory->destroy(B);
    memory->destroy(rho0_B);
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHCast::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  memory->create(hpair, n + 1, n + 1, "pair:hpair");
  memory->create(rho0, n + 1, "pair:rho0");
  memory->create(c0, n + 1, "pair:c0");
  memory->create(mu, n + 1, "pair:mu");
  memory->create(B, n + 1, "pair:B");
  memory->create(rho0_B, n + 1, "pair:rho0_B");
  for (int i = 0; i <= n; i++) {
    rho0[i] = c0[i] = mu[i] = B[i] = rho0_B[i] = 0.0;
    for (int j = 0; j <= n; j++) {
      setflag[i][j] = 0;
      hpair[i][j] = 0.0;
      cutsq[i][j] = 0.0;
    }
  }
}

/* ----------------------------------------------------------------------
   pair_style sphcast kernel cubic|wendland [viscosity laminar|artificial ALPHA|none]
                      [gamma G] [pb PB] [diffusion molteni DELTA|fourtakas DELTA|none]
                      [kgc yes|no] [tensile yes|no|EPS N]
------------------------------------------------------------------------- */

void PairSPHCast::settings(int narg, char **arg)
{
  if (narg < 2) utils::missing_cmd_args(FLERR, "pair_style sphcast", error);
  // a repeated pair_style command starts again from the defaults
  kernel_kind = KERNEL_CUBIC;
  visc_kind = VISC_LAMINAR;
  visc_alpha = 0.0;
  gamma = 7.0;
  pb = 0.0;
  diff_kind = DIFF_MOLTENI;    // density diffusion is part of the default scheme
  diff_delta = 0.1;
  kgc_on = tensile_on = 0;
  warned_norm = false;
  tensile_eps = 0.2;
  tensile_n = 4;
  bool have_kernel = false;
  int iarg = 0;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key != "kernel" && key != "viscosity" && key != "gamma" && key != "pb" &&
        key != "diffusion" && key != "kgc" && key != "tensile")
      error->all(FLERR, "Pair style sphcast: unknown keyword {}", key);
    if (iarg + 1 >= narg)
      error->all(FLERR, "Pair style sphcast: keyword {} needs a value", key);
    const std::string val = arg[iarg + 1];
    if (key == "kernel") {
      if (val == "cubic") kernel_kind = KERNEL_CUBIC;
      else if (val == "wendland") kernel_kind = KERNEL_WENDLAND;
      else error->all(FLERR, "Pair style sphcast: unknown kernel {} (cubic or wendland)", val);
      have_kernel = true;
    } else if (key == "viscosity") {
      if (val == "laminar") visc_kind = VISC_LAMINAR;
      else if (val == "none") visc_kind = VISC_NONE;
      else if (val == "artificial") {
        if (iarg + 2 >= narg)
          error->all(FLERR, "Pair style sphcast: viscosity artificial needs a value ALPHA");
        visc_kind = VISC_ARTIFICIAL;
        visc_alpha =
            parse_number(error, "Pair style sphcast", "viscosity artificial", arg[iarg + 2]);
        if (!(visc_alpha > 0.0 && visc_alpha <= 1.0))
          error->all(FLERR, "Pair style sphcast: viscosity artificial {} must be in (0,1]",
                     arg[iarg + 2]);
        iarg++;
      } else
        error->all(FLERR,
                   "Pair style sphcast: unknown viscosity {} (laminar, artificial ALPHA or none)",
                   val);
    } else if (key == "diffusion") {
      if (val == "none") {
        diff_kind = DIFF_NONE;
      } else if (val == "molteni" || val == "fourtakas") {
        if (iarg + 2 >= narg)
          error->all(FLERR, "Pair style sphcast: diffusion {} needs a value DELTA", val);
        diff_kind = val == "molteni" ? DIFF_MOLTENI : DIFF_FOURTAKAS;
        diff_delta = parse_number(error, "Pair style sphcast", "diffusion " + val, arg[iarg + 2]);
        if (!(diff_delta > 0.0 && diff_delta <= 1.0))
          error->all(FLERR, "Pair style sphcast: diffusion {} {} must be in (0,1]", val,
                     arg[iarg + 2]);
        iarg++;
      } else
        error->all(FLERR,
                   "Pair style sphcast: unknown diffusion {} (molteni DELTA, fourtakas DELTA or "
                   "none)",
                   val);
    } else if (key == "kgc") {
      kgc_on = sphcast::parse_yes_no(error, "Pair style sphcast", key, val.c_str());
    } else if (key == "tensile") {
      if (val == "yes" || val == "no") {
        tensile_on = val == "yes";
        tensile_eps = 0.2;
        tensile_n = 4;
      } else if (utils::is_double(val)) {
        if (iarg + 2 >= narg || !utils::is_integer(arg[iarg + 2]))
          error->all(FLERR, "Pair style sphcast: tensile {} needs an integer exponent N "
                     "(tensile yes, no or EPS N)", val);
        tensile_on = 1;
        tensile_eps = parse_number(error, "Pair style sphcast", "tensile EPS", arg[iarg + 1]);
        if (!(tensile_eps > 0.0 && tensile_eps <= 1.0))
          error->all(FLERR, "Pair style sphcast: tensile EPS {} must be in (0,1]", val);
        tensile_n = parse_int(error, "Pair style sphcast", "tensile N", arg[iarg + 2]);
        if (tensile_n < 1 || tensile_n > 16)
          error->all(FLERR, "Pair style sphcast: tensile N {} must be in 1..16", arg[iarg + 2]);
        iarg++;
      } else
        error->all(FLERR, "Pair style sphcast: tensile {} must be yes, no or EPS N", val);
    } else if (key == "gamma") {
      gamma = parse_number(error, "Pair style sphcast", key, val.c_str());
      if (!(gamma >= 1.0)) error->all(FLERR, "Pair style sphcast: gamma {} must be >= 1", val);
    } else if (key == "pb") {
      pb = parse_number(error, "Pair style sphcast", key, val.c_str());
      if (!(pb >= 0.0)) error->all(FLERR, "Pair style sphcast: pb {} must be >= 0", val);
    } else {
      error->all(FLERR, "Pair style sphcast: unknown keyword {}", key);
    }
    iarg += 2;
  }
  if (!have_kernel)
    error->all(FLERR, "Pair style sphcast: the kernel keyword is required (kernel cubic|wendland)");
}

/* ----------------------------------------------------------------------
   pair_coeff I J rho0 c0 mu h
------------------------------------------------------------------------- */

void PairSPHCast::coeff(int narg, char **arg)
{
  if (narg < 6) utils::missing_cmd_args(FLERR, "pair_coeff (sphcast)", error);
  if (narg > 6)
    error->all(FLERR, "Pair_coeff sphcast: expected I J rho0 c0 mu h, extra word {}", arg[6]);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  const std::string cmd = "Pair_coeff sphcast";
  parse_types(error, cmd, arg[0], atom->ntypes, ilo, ihi);
  parse_types(error, cmd, arg[1], atom->ntypes, jlo, jhi);

  const double rho0_one = parse_number(error, cmd, "rho0", arg[2]);
  const double c0_one = parse_number(error, cmd, "c0", arg[3]);
  const double mu_one = parse_number(error, cmd, "mu", arg[4]);
  const double h_one = parse_number(error, cmd, "h", arg[5]);
  if (!(rho0_one > 0.0)) error->all(FLERR, "Pair_coeff sphcast: rho0 {} must be > 0", arg[2]);
  if (!(c0_one > 0.0)) error->all(FLERR, "Pair_coeff sphcast: c0 {} must be > 0", arg[3]);
  if (!(mu_one >= 0.0)) error->all(FLERR, "Pair_coeff sphcast: mu {} must be >= 0", arg[4]);
  if (!(h_one > 0.0)) error->all(FLERR, "Pair_coeff sphcast: h {} must be > 0", arg[5]);
  // B = rho0 c0^2 / gamma (gamma >= 1) must be a finite number, else every pressure is inf or nan
  if (!std::isfinite(rho0_one * c0_one * c0_one))
    error->all(FLERR, "Pair_coeff sphcast: rho0 c0^2 = {} x {}^2 is beyond the range of a double",
               arg[2], arg[3]);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    rho0[i] = rho0_one;
    c0[i] = c0_one;
    mu[i] = mu_one;
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      hpair[i][j] = h_one;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Pair_coeff sphcast: incorrect args for pair coefficients");
}

/* ---------------------------------------------------------------------- */

void PairSPHCast::init_style()
{
  if (!atom->rho_flag || !atom->vest_flag)
    error->all(FLERR, "Pair style sphcast requires atom_style sph (rho, drho, vest)");
  if (domain->dimension != 2 && domain->dimension != 3)
    error->all(FLERR, "Pair style sphcast: dimension {} not supported", domain->dimension);

  // one smoothing length for all interacting type pairs
  h_global = 0.0;
  const int n = atom->ntypes;
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) {
      if (!setflag[i][j]) continue;
      if (h_global == 0.0) h_global = hpair[i][j];
      else if (hpair[i][j] != h_global)
        error->all(FLERR,
                   "Pair style sphcast: all type pairs must share one h (found {} and {} for "
                   "types {} {})",
                   h_global, hpair[i][j], i, j);
    }
  for (int i = 1; i <= n; i++) {
    B[i] = rho0[i] * c0[i] * c0[i] / gamma;
    rho0_B[i] = B[i] > 0.0 ? rho0[i] / B[i] : 0.0;
  }

  // shifting is a keyword of fix sphcast/integrate; its gradient is summed in this loop
  shift_on = 0;
  shift_dx_ptr = nullptr;
  for (auto &ifix : modify->get_fix_by_style("^sphcast/integrate")) {
    auto *src = dynamic_cast<sphcast::ShiftSource *>(ifix);
    if (!src) continue;
    const sphcast::ShiftView s = src->shift_view();
    if (s.on) {
      shift_on = 1;
      shift_dx_ptr = s.dx;    // set in the fix's init()
    }
  }
  comm_reverse = std::max(shift_on ? 4 : 0, kgc_on ? 6 : 0);
  comm_forward = kgc_on ? 6 : 0;

  // tensile: dx of f = W(r)/W(dx), the mean spacing (m/rho0)^(1/d) of all particles now
  if (tensile_on)
    tensile_dx = mean_spacing(atom, 1, rho0, domain->dimension, world, h_global / 1.2);

  // a kernel and h whose gradient is off by more than 1 % on the particles' own lattice
  // (the mean spacing (m/rho0)^(1/d) of all particles): say what to use instead, an h whose
  // support 2h stays within the usual 3 wall layers (a larger support reaches past them and
  // the fluid leaks: cubic at 1.6 dx in the 3D tank, docs/pair_sphcast.md)
  if (!kgc_on && !warned_norm) {    // the same on every rank: mean_spacing is collective
    const int dim = domain->dimension;
    const double dx = mean_spacing(atom, 1, rho0, dim, world, -1.0);
    if (dx > 0.0) {
      const double N = with_kernel(model().kernel, dim, [&](auto k) {
        return gradient_normalisation<decltype(k)>(h_global, dx);
      });
      const char *kname = kernel_kind == KERNEL_WENDLAND ? "wendland" : "cubic";
      const char *better = kernel_kind == KERNEL_WENDLAND
          ? "h = 1.5 dx keeps it within 0.3 %"
          : (dim == 3 ? "h = 1.3 dx keeps it within 0.7 % (or kernel wendland at 1.5 dx)"
                      : "h = 1.25 dx keeps it within 0.1 % (or kernel wendland at 1.5 dx)");
      if (std::fabs(N - 1.0) > 0.01 && comm->me == 0)
        error->warning(FLERR,
                       "Pair style sphcast: kernel {} at h = {:.3g} dx (dx = {:.6g}, from the "
                       "particles' mass and rho0) has a gradient normalisation of {:.4f} on the "
                       "particles' lattice ({:+.1f} %): pressure gradient and div v are off by as "
                       "much; {}, or kgc yes corrects it (docs/pair_sphcast.md)",
                       kname, h_global / dx, dx, N, 100.0 * (N - 1.0), better);
      warned_norm = true;
    }
  }

  // walls: fix sphcast/wall supplies P_b (as rho_b), normals and the no-slip velocity
  wallfix = nullptr;
  wallsrc = nullptr;
  for (auto &ifix : modify->get_fix_by_style("^sphcast/wall")) {
    auto *src = dynamic_cast<sphcast::WallSource *>(ifix);
    if (!src) continue;
    wallfix = ifix;
    wallsrc = src;
    const sphcast::WallView w = src->wall_view();
    wall_model = w.model;
    wall_noslip = w.noslip;
    wall_approach = w.approach;
    wall_tension = w.tension;
    wallbit = ifix->groupbit;
  }

  // types that hold only wall particles (at least one atom, none outside the wall group):
  // their type pairs get a zero cutoff in init_one(), hence a zero list cutoff in LAMMPS'
  // Neighbor::init: no wall-wall pair is listed, without 'neigh_modify exclude' and its
  // per-candidate test in every list build (docs/performance.md)
  wall_only.assign(n + 1, 0);
  if (wallfix) {
    std::vector<bigint> cnt(2 * (n + 1), 0), all(2 * (n + 1), 0);
    const int *type = atom->type;
    const int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++) {
      cnt[type[i]]++;
      if (mask[i] & wallbit) cnt[n + 1 + type[i]]++;
    }
    MPI_Allreduce(cnt.data(), all.data(), 2 * (n + 1), MPI_LMP_BIGINT, MPI_SUM, world);
    bigint nwall = 0, nwall_only = 0;
    for (int t = 1; t <= n; t++) {
      wall_only[t] = all[t] > 0 && all[t] == all[n + 1 + t];
      nwall += all[n + 1 + t];
      if (wall_only[t]) nwall_only += all[n + 1 + t];
    }
    // an exclusion that only removes wall-wall pairs is redundant now, and LAMMPS tests
    // every candidate pair of every list build against it (most of a build's time)
    // (the counts, not neighbor->exclude: Neighbor::init sets that after this init)
    bool redundant = (neighbor->nex_type > 0 || neighbor->nex_group > 0) && nwall > 0 &&
        nwall_only == nwall && neighbor->nex_mol == 0;
    for (int k = 0; redundant && k < neighbor->nex_type; k++)
      redundant = wall_only[neighbor->ex1_type[k]] && wall_only[neighbor->ex2_type[k]];
    for (int k = 0; redundant && k < neighbor->nex_group; k++)
      redundant = group->bitmask[neighbor->ex1_group[k]] == wallbit &&
          group->bitmask[neighbor->ex2_group[k]] == wallbit;    // ex1_bit: set by Neighbor::init
    if (redundant && !warned_exclude && comm->me == 0)
      error->warning(FLERR,
                     "Pair style sphcast: 'neigh_modify exclude' only removes wall-wall pairs, "
                     "which this pair style never lists (the wall particles have types of their "
                     "own); drop it: it slows every neighbour list build");
    if (redundant) warned_exclude = true;
  }

  if (BASE_ONLY &&
      (kernel_kind != KERNEL_CUBIC || visc_kind != VISC_LAMINAR || diff_kind != DIFF_MOLTENI ||
       shift_on || kgc_on || tensile_on || !wallfix || wall_model == 0))
    error->all(FLERR, "Pair style sphcast: this plugin was built with SPHCAST_BASE_ONLY, which "
                      "has only kernel cubic, viscosity laminar, diffusion molteni, fix sphcast/wall "
                      "adami, "
                      "no shifting, kgc no and tensile no");

  // diffusion fourtakas: g from fix gravity (the last one, as fix sphcast/wall takes it)
  if (!gravity_.find(modify) && diff_kind == DIFF_FOURTAKAS && comm->me == 0)
    error->warning(FLERR, "Pair style sphcast: diffusion fourtakas without fix gravity: g = 0, "
                          "the same term as diffusion molteni");

  neighbor->add_request(this);
}

/* ---------------------------------------------------------------------- */

double PairSPHCast::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    if (setflag[i][i] && setflag[j][j]) {
      if (hpair[i][i] != hpair[j][j])
        error->all(FLERR, "Pair style sphcast: types {} and {} have different h ({} vs {})", i,
                   j, hpair[i][i], hpair[j][j]);
      hpair[i][j] = hpair[i][i];
    } else
      error->all(FLERR, "Pair style sphcast: pair_coeff for types {} {} is not set", i, j);
  }
  hpair[j][i] = hpair[i][j];
  if ((int) wall_only.size() > std::max(i, j) && wall_only[i] && wall_only[j])
    return 0.0;    // wall-wall: never listed (init_style)
  return 2.0 * hpair[i][j];    // kernel support
}

/* ---------------------------------------------------------------------- */

void *PairSPHCast::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "rho0") == 0) return (void *) rho0;
  if (strcmp(str, "c0") == 0) return (void *) c0;
  if (strcmp(str, "mu") == 0) return (void *) mu;
  if (strcmp(str, "B") == 0) return (void *) B;
  if (strcmp(str, "wall_only") == 0) return (void *) wall_only.data();    // per type, int
  dim = 0;
  if (strcmp(str, "h") == 0) return (void *) &h_global;
  if (strcmp(str, "gamma") == 0) return (void *) &gamma;
  if (strcmp(str, "pb") == 0) return (void *) &pb;
  if (strcmp(str, "kernel") == 0) return (void *) &kernel_kind;
  dim = 2;
  if (strcmp(str, "shift/gradc") == 0) return (void *) gradc;
  return nullptr;
}

/* ----------------------------------------------------------------------
   per-particle P, 1/rho, mass, viscosity parameter for owned and ghost particles (once per
   step)
------------------------------------------------------------------------- */

void PairSPHCast::precompute()
{
  const int nall = atom->nlocal + atom->nghost;
  if ((int) part_.size() < nall) {
    part_.resize(nall + nall / 8 + 16);
    pos_.resize(part_.size());
  }
  double **x = atom->x;
  double **vest = atom->vest;
  const double *rho = atom->rho;
  const int *type = atom->type;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const double gam = gamma;
  const int *mask = atom->mask;
  const int wbit = wallfix ? wallbit : 0;
  const double *vpar = visc_kind == VISC_ARTIFICIAL ? c0 : mu;
  packed_step = update->ntimestep;
  auto pack = [&](const int i) {
    const int t = type[i];
    if (!(rho[i] > 0.0)) {
      // 0: never set (atom_style sph starts at 0); negative or NaN at a later step: the run
      // went unstable (a step too large for the scene, or a particle squeezed into a wall)
      if (rho[i] == 0.0 || update->ntimestep == update->beginstep)
        error->one(FLERR,
                   "Pair style sphcast: atom {} has density {} at step {}; set rho0 with "
                   "'set group ... sph/rho'",
                   atom->tag[i], rho[i], update->ntimestep);
      error->one(FLERR,
                 "Pair style sphcast: atom {} has density {} at step {}: the run has become "
                 "unstable; use a smaller time step (fix sphcast/integrate dt/cfl, or timestep)",
                 atom->tag[i], rho[i], update->ntimestep);
    }
    const TaitEOS eos{rho0[t], B[t], gam, pb};
    Position &q = pos_[i];
    q.x[0] = x[i][0];
    q.x[1] = x[i][1];
    q.x[2] = x[i][2];
    q.pad = 0.0;
    Particle &p = part_[i];
    p.v[0] = vest[i][0];
    p.v[1] = vest[i][1];
    p.v[2] = vest[i][2];
    p.P = eos.pressure(rho[i]);
    p.irho = 1.0 / rho[i];
    p.m = rmass ? rmass[i] : mass[t];
    p.vpar = vpar[t];
    p.kind = (mask[i] & wbit) ? 1 : 0;
    p.type = t;
  };
  // with fix sphcast/wall, only the atoms the list pairs can reach: wall particles without
  // a fluid pair are never read, so idle walls cost nothing here
  const std::vector<int> *only = wallsrc ? wallsrc->pair_atoms() : nullptr;
  if (only)
    for (const int i : *only) pack(i);
  else
    for (int i = 0; i < nall; i++) pack(i);
}

/* ---------------------------------------------------------------------- */

namespace {
// an alternative of a policy axis: the policy's type, chosen at run time by a std::variant
template <class T> struct Tag {
  using type = T;
};
// one variant per policy axis; with SPHCAST_BASE_ONLY only the base policy of each
template <class Full, class Base> using Axis = std::conditional_t<BASE_ONLY, Base, Full>;
// v = t where T is one of the variant's alternatives; nothing where it is not (the base-only
// build, whose axes hold only the base policies: init_style has refused the others)
template <class T, class V> struct IsAlternative;
template <class T, class... A>
struct IsAlternative<T, std::variant<A...>> : std::disjunction<std::is_same<T, A>...> {};
template <class V, class T> inline void choose(V &v, const T &t)
{
  if constexpr (IsAlternative<T, V>::value) v = t;
}
using KernelAxis = Axis<std::variant<Tag<CubicSpline<2>>, Tag<CubicSpline<3>>, Tag<WendlandC2<2>>,
                                     Tag<WendlandC2<3>>>,
                        std::variant<Tag<CubicSpline<2>>, Tag<CubicSpline<3>>>>;
using ViscAxis = Axis<std::variant<Tag<LaminarViscosity>, Tag<ArtificialViscosity>, Tag<NoViscosity>>,
                      std::variant<Tag<LaminarViscosity>>>;
using ShiftAxis = Axis<std::variant<Tag<NoShift>, Tag<FickianShift>>, std::variant<Tag<NoShift>>>;
using DiffAxis = Axis<std::variant<Tag<MolteniDiffusion>, Tag<FourtakasDiffusion>, Tag<NoDiffusion>>,
                      std::variant<Tag<MolteniDiffusion>>>;
using WallAxis = Axis<std::variant<NoWall, PaperWall, AdamiWall>, std::variant<AdamiWall>>;
using CorrAxis = Axis<std::variant<Tag<Corrections<NoKgc, NoTensile>>, Tag<Corrections<Kgc, NoTensile>>,
                                   Tag<Corrections<NoKgc, MonaghanTensile>>,
                                   Tag<Corrections<Kgc, MonaghanTensile>>>,
                      std::variant<Tag<Corrections<NoKgc, NoTensile>>>>;
}    // namespace

/* ----------------------------------------------------------------------
   one force call: the per-particle records, the kgc matrices, the pair pass with its
   policies chosen once (one std::visit over the axes; init_style has refused with
   SPHCAST_BASE_ONLY every setting outside the base policies), the shift's communication
------------------------------------------------------------------------- */

void PairSPHCast::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  precompute();
  const int dim = domain->dimension;

  // the policies of this call, one alternative per axis
  KernelAxis kernel = Tag<CubicSpline<2>>();
  if (dim == 3) kernel = Tag<CubicSpline<3>>();
  ViscAxis visc = Tag<LaminarViscosity>();
  ShiftAxis shift = Tag<NoShift>();
  DiffAxis diff = Tag<MolteniDiffusion>();
  CorrAxis corr = Tag<Corrections<NoKgc, NoTensile>>();
  const sphcast::WallView view = wallsrc ? wallsrc->wall_view() : sphcast::WallView{};
  AdamiWall adami;
  adami.normal = view.normal;
  adami.vtilde = view.vtilde;
  adami.noslip = wall_noslip != 0;
  WallAxis wall = adami;
  if constexpr (!BASE_ONLY) {
    if (kernel_kind == KERNEL_WENDLAND) {
      if (dim == 3) choose(kernel, Tag<WendlandC2<3>>());
      else choose(kernel, Tag<WendlandC2<2>>());
    }
    if (visc_kind == VISC_ARTIFICIAL) choose(visc, Tag<ArtificialViscosity>());
    else if (visc_kind == VISC_NONE) choose(visc, Tag<NoViscosity>());
    if (shift_on) choose(shift, Tag<FickianShift>());
    if (diff_kind == DIFF_FOURTAKAS) choose(diff, Tag<FourtakasDiffusion>());
    else if (diff_kind == DIFF_NONE) choose(diff, Tag<NoDiffusion>());
    if (kgc_on && tensile_on) choose(corr, Tag<Corrections<Kgc, MonaghanTensile>>());
    else if (kgc_on) choose(corr, Tag<Corrections<Kgc, NoTensile>>());
    else if (tensile_on) choose(corr, Tag<Corrections<NoKgc, MonaghanTensile>>());
    if (!wallsrc) choose(wall, NoWall());
    else if (wall_model == 0) {
      PaperWall paper;
      paper.normal = view.normal;
      paper.vtilde = view.vtilde;
      paper.approach = wall_approach != 0;
      choose(wall, paper);
    }
  }

  // kgc: every particle's correction matrix (with its ghosts'), which the pair pass reads
  if constexpr (!BASE_ONLY) {
    if (kgc_on)
      std::visit([&](auto k) { kgc_matrices<typename decltype(k)::type>(); }, kernel);
  }

  // the pair pass
  std::visit(
      [&](auto k, auto v, auto s, auto d, const auto &w, auto c) {
        using W = std::decay_t<decltype(w)>;
        eval<typename decltype(k)::type, typename decltype(v)::type, typename decltype(s)::type,
             typename decltype(d)::type, W, typename decltype(c)::type>(w);
      },
      kernel, visc, shift, diff, wall, corr);

  // shifting: the ghosts' colour-gradient sums back to their owners
  if constexpr (!BASE_ONLY) {
    if (shift_on) {
      comm_stage = COMM_SHIFT;
      if (force->newton_pair) comm->reverse_comm(this);
    }
  }
}

/* ----------------------------------------------------------------------
   the policies' parameters (once per compute())
------------------------------------------------------------------------- */

void PairSPHCast::init_policy(ArtificialViscosity &v)
{
  v.ah2 = visc_alpha * h_global * h_global;
  v.eta2 = 0.01 * h_global * h_global;
}

double PairSPHCast::diffusion_coef()
{
  double c0max = 0.0;
  for (int t = 1; t <= atom->ntypes; t++) c0max = std::max(c0max, c0[t]);
  return 2.0 * diff_delta * h_global * c0max;
}

void PairSPHCast::init_policy(MolteniDiffusion &d)
{
  d.coef = diffusion_coef();
}

void PairSPHCast::init_policy(FourtakasDiffusion &d)
{
  d.coef = diffusion_coef();
  d.rho0 = rho0;
  d.rho0_B = rho0_B;
  d.set_gamma(gamma);
  gravity_.get(update->setupflag, d.g);    // sphcast_gravity.h
}

/* ----------------------------------------------------------------------
   pass 1 of the pair loops: the entries jlist[j0..j1) inside the support of i
   (0 < r^2 < cut2; r^2 is a sum of squares, so > 0 is != 0), their indices compacted into
   jb in list order; returns how many. With AVX-512VL four entries at a time: one 32-byte load
   per position and a 4x4 transpose (no gather instructions: they are slow with current
   microcode), a compress-store of the kept indices; the same result as the scalar loop.
------------------------------------------------------------------------- */

static inline __attribute__((always_inline)) int
compact_support(const int *jlist, const int j0, const int j1, const PairSPHCast::Position *pos,
                const double xi, const double yi, const double zi, const double cut2, int *jb)
{
  int n = 0;
  int jj = j0;
#if SPHCAST_AVX512
  const __m256d vzero = _mm256_setzero_pd(), vcut2 = _mm256_set1_pd(cut2);
  const __m128i vneighmask = _mm_set1_epi32(NEIGHMASK);
  const __m256d wxi = _mm256_set1_pd(xi), wyi = _mm256_set1_pd(yi), wzi = _mm256_set1_pd(zi);
  for (; jj + 4 <= j1; jj += 4) {
    const __m128i jv =
        _mm_and_si128(_mm_loadu_si128((const __m128i *) (jlist + jj)), vneighmask);
    const __m256d a0 = _mm256_load_pd(pos[_mm_extract_epi32(jv, 0)].x);
    const __m256d a1 = _mm256_load_pd(pos[_mm_extract_epi32(jv, 1)].x);
    const __m256d a2 = _mm256_load_pd(pos[_mm_extract_epi32(jv, 2)].x);
    const __m256d a3 = _mm256_load_pd(pos[_mm_extract_epi32(jv, 3)].x);
    const __m256d t0 = _mm256_unpacklo_pd(a0, a1);    // x0 x1 z0 z1
    const __m256d t1 = _mm256_unpackhi_pd(a0, a1);    // y0 y1 p0 p1
    const __m256d t2 = _mm256_unpacklo_pd(a2, a3);    // x2 x3 z2 z3
    const __m256d t3 = _mm256_unpackhi_pd(a2, a3);    // y2 y3 p2 p3
    const __m256d X = _mm256_permute2f128_pd(t0, t2, 0x20);
    const __m256d Y = _mm256_permute2f128_pd(t1, t3, 0x20);
    const __m256d Z = _mm256_permute2f128_pd(t0, t2, 0x31);
    const __m256d dx = _mm256_sub_pd(wxi, X);
    const __m256d dy = _mm256_sub_pd(wyi, Y);
    const __m256d dz = _mm256_sub_pd(wzi, Z);
    const __m256d rsq = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const __mmask8 keep = _mm256_cmp_pd_mask(rsq, vcut2, _CMP_LT_OQ) &
        _mm256_cmp_pd_mask(rsq, vzero, _CMP_GT_OQ);
    _mm_mask_compressstoreu_epi32(jb + n, keep, jv);
    n += __builtin_popcount((unsigned) keep);
  }
#endif
  for (; jj < j1; jj++) {    // the scalar loop (the remainder after the AVX-512 one)
    const int j = jlist[jj] & NEIGHMASK;
    const double dx = xi - pos[j].x[0];
    const double dy = yi - pos[j].x[1];
    const double dz = zi - pos[j].x[2];
    const double rsq = dx * dx + dy * dy + dz * dz;
    jb[n] = j;
    n += (rsq < cut2) & (rsq > 0.0);
  }
  return n;
}

/* ----------------------------------------------------------------------
   the kernel sums of fix sphcast/integrate's reinit over this step's list (sphcast_physics
   has the formula): for the atoms in the group bit, sum m_j W_ij, sum W_ij and
   sum W_ij (x_j - x_i) over the pairs inside the support, added in list order into ks (owned
   and, with newton, ghost rows); returns W(0). Reads the positions packed by this step's
   compute() (valid_step() tells the fix): pass 1 of the force loop, then the sums.
------------------------------------------------------------------------- */

double PairSPHCast::reinit_sums(double **ks, const int bit, const bool shepard)
{
  if (shepard) return reinit_sums_k<true>(ks, bit);
  return reinit_sums_k<false>(ks, bit);
}

template <bool SHEP> double PairSPHCast::reinit_sums_k(double **ks, const int bit)
{
  return with_kernel(model().kernel, domain->dimension,
                     [&](auto k) { return kernel_sums<decltype(k), SHEP>(ks, bit); });
}

double PairSPHCast::lattice_sum(const double a) const
{
  return with_kernel(model().kernel, domain->dimension,
                     [&](auto k) { return lattice_sum_k<decltype(k)>(a); });
}

template <class Kernel> double PairSPHCast::lattice_sum_k(const double a) const
{
  Kernel W;
  W.set_h(h_global);
  const int n = static_cast<int>(std::ceil(2.0 * h_global / a));
  const int nz = domain->dimension == 3 ? n : 0;
  double s = 0.0;
  for (int i = -n; i <= n; i++)
    for (int j = -n; j <= n; j++)
      for (int k = -nz; k <= nz; k++) {
        const double r = a * std::sqrt(double(i * i + j * j + k * k));
        if (r < 2.0 * h_global) s += W.w(r);
      }
  return s;
}

template <class Kernel, bool SHEP> double PairSPHCast::kernel_sums(double **ks, const int bit)
{
  Kernel W;
  W.set_h(h_global);
  const double cut2 = 4.0 * h_global * h_global;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_pair;
  const Position *const pos = pos_.data();
  const Particle *const part = part_.data();
  constexpr int CHUNK = 64;
  alignas(64) int jb[CHUNK];
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    const int ini = mask[i] & bit;
    const double xi = pos[i].x[0], yi = pos[i].x[1], zi = pos[i].x[2];
    const double mi = part[i].m;
    for (int j0 = 0; j0 < jnum; j0 += CHUNK) {
      const int n = compact_support(jlist, j0, std::min(jnum, j0 + CHUNK), pos, xi, yi, zi,
                                    cut2, jb);
      for (int k = 0; k < n; k++) {
        const int j = jb[k];
        const int inj = (mask[j] & bit) && (newton || j < nlocal);
        if (!ini && !inj) continue;
        const double d0 = pos[j].x[0] - xi, d1 = pos[j].x[1] - yi, d2 = pos[j].x[2] - zi;
        const double w = W.w(std::sqrt(d0 * d0 + d1 * d1 + d2 * d2));
        if (ini) {
          double *s = ks[i];
          s[0] += part[j].m * w;
          if constexpr (SHEP) s[5] += part[j].m * part[j].irho * w;
          s[1] += w;
          s[2] += w * d0;
          s[3] += w * d1;
          s[4] += w * d2;
        }
        if (inj) {
          double *s = ks[j];
          s[0] += mi * w;
          if constexpr (SHEP) s[5] += mi * part[i].irho * w;
          s[1] += w;
          s[2] -= w * d0;
          s[3] -= w * d1;
          s[4] -= w * d2;
        }
      }
    }
  }
  return W.w(0.0);
}

/* ----------------------------------------------------------------------
   kgc pre-pass: M_i = - sum_j V_j F_ij x_ij (x) x_ij over the pairs inside the support
   (fluid and wall neighbours alike; the ghosts' sums reverse-communicated under newton on),
   L_i = I + s (M_i^-1 - I) for the owned particles (Eigen: the inverse and the smallest
   eigenvalue of the 2x2 or 3x3 block, see sphcast_physics.h for s), then L of the ghosts by
   forward communication.
------------------------------------------------------------------------- */

template <class Kernel> void PairSPHCast::kgc_matrices()
{
  constexpr int DIM = Kernel::dim;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  if (atom->nmax > nmax_kgc) {
    delete[] kgcm;
    nmax_kgc = atom->nmax;
    kgcm = new KgcMatrix[nmax_kgc];
  }
  const int newton = force->newton_pair;
  const int nclear = newton ? nall : nlocal;
  for (int k = 0; k < nclear; k++)
    for (int c = 0; c < 6; c++) kgcm[k].a[c] = 0.0;

  Kernel W;
  W.set_h(h_global);
  const double cut2 = 4.0 * h_global * h_global;
  const Position *const pos = pos_.data();
  const Particle *const part = part_.data();
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xi = pos[i].x[0], yi = pos[i].x[1], zi = pos[i].x[2];
    const double Vi = part[i].m * part[i].irho;
    double mi[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double d[3] = {xi - pos[j].x[0], yi - pos[j].x[1], zi - pos[j].x[2]};
      const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (!(rsq < cut2 && rsq > 0.0)) continue;
      const double mF = -W.F(std::sqrt(rsq));    // -F >= 0
      const double p[6] = {d[0] * d[0], d[1] * d[1], d[2] * d[2],
                           d[0] * d[1], d[0] * d[2], d[1] * d[2]};
      const double wj = part[j].m * part[j].irho * mF, wi = Vi * mF;
      for (int c = 0; c < 6; c++) mi[c] += wj * p[c];
      if (newton || j < nlocal)
        for (int c = 0; c < 6; c++) kgcm[j].a[c] += wi * p[c];
    }
    for (int c = 0; c < 6; c++) kgcm[i].a[c] += mi[c];
  }
  if (newton) {
    comm_stage = COMM_KGC;
    comm->reverse_comm(this);
  }

  int ncorr = 0;
  for (int i = 0; i < nlocal; i++) {
    double *a = kgcm[i].a;
    double L[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
    double s = 0.0;
    if constexpr (DIM == 2) {
      Eigen::Matrix2d M;
      M << a[0], a[3], a[3], a[1];
      const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>()
                              .computeDirect(M, Eigen::EigenvaluesOnly)
                              .eigenvalues()
                              .minCoeff();
      s = std::min(1.0, std::max(0.0, (lmin - KGC_LMIN0) / (KGC_LMIN1 - KGC_LMIN0)));
      if (s > 0.0) {
        const Eigen::Matrix2d Li = M.inverse();
        for (int r = 0; r < 2; r++)
          for (int c = 0; c < 2; c++) L[r][c] += s * (Li(r, c) - L[r][c]);
      }
    } else {
      Eigen::Matrix3d M;
      M << a[0], a[3], a[4], a[3], a[1], a[5], a[4], a[5], a[2];
      const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>()
                              .computeDirect(M, Eigen::EigenvaluesOnly)
                              .eigenvalues()
                              .minCoeff();
      s = std::min(1.0, std::max(0.0, (lmin - KGC_LMIN0) / (KGC_LMIN1 - KGC_LMIN0)));
      if (s > 0.0) {
        const Eigen::Matrix3d Li = M.inverse();
        for (int r = 0; r < 3; r++)
          for (int c = 0; c < 3; c++) L[r][c] += s * (Li(r, c) - L[r][c]);
      }
    }
    ncorr += s > 0.0;
    // symmetric: store the upper triangle
    a[0] = L[0][0];
    a[1] = L[1][1];
    a[2] = L[2][2];
    a[3] = 0.5 * (L[0][1] + L[1][0]);
    a[4] = 0.5 * (L[0][2] + L[2][0]);
    a[5] = 0.5 * (L[1][2] + L[2][1]);
  }
  kgc_ncorr = ncorr;
  comm->forward_comm(this);
}

/* ----------------------------------------------------------------------
   the hot loop, in three passes over chunks of each neighbour list so that the middle
   one vectorises:
     1. geometry: x_ij and r^2 for every entry; the entries inside the support are
        compacted into small local arrays without a branch;
     2. terms: one line per term for the compacted pairs, written to local arrays
        (no stores outside them, so the compiler vectorises it, gathers included);
     3. sums: i's sums and the scatter to j, in the list's order (same sums, same
        rounding as a single loop).
   A per-pair branch that only changes values (e.g. a wall policy on pi.kind | pj.kind)
   belongs in pass 2 as a select on loaded values; one that must write elsewhere in pass 3.
------------------------------------------------------------------------- */

template <class Kernel, class Visc, class Shift, class Diff, class Wall, class Corr>
void PairSPHCast::eval(const Wall &wall)
{
  using KgcP = typename Corr::KgcPolicy;
  using TensileP = typename Corr::TensilePolicy;
  const int NEWTON_PAIR = force->newton_pair;    // runtime flags (see the file's header)
  const int EVFLAG = evflag;
  double *const f = &atom->f[0][0];    // contiguous nmax x 3
  double *const drho = atom->drho;
  const int nlocal = atom->nlocal;
  const Position *const pos = pos_.data();
  const Particle *const part = part_.data();

  Kernel W;
  W.set_h(h_global);
  Visc visc;
  init_policy(visc);
  const double cut2 = 4.0 * h_global * h_global;
  const double pfloor = wall_tension ? -HUGE_VAL : pb;    // the fluid's P in the wall term
  Shift shift;
  Diff diff;
  init_policy(diff);
  const KgcMatrix *const Lm = kgcm;
  TensileP tens;
  if constexpr (TensileP::enabled) {
    tens.eps = tensile_eps;
    tens.n = tensile_n;
    tens.iWdx = 1.0 / W.w(tensile_dx);
  }
  double **gc = gradc;
  if constexpr (Shift::enabled) {
    shift_dx = shift_dx_ptr ? *shift_dx_ptr : 0.0;
    if (!(shift_dx > 0.0)) error->all(FLERR, "Pair style sphcast: shifting spacing not set");
    shift.iWdx = 1.0 / W.w(shift_dx);
    const int nall = atom->nlocal + atom->nghost;
    if (atom->nmax > nmax_gradc) {
      nmax_gradc = atom->nmax;
      memory->destroy(gradc);
      memory->create(gradc, nmax_gradc, 4, "pair:gradc");
      gc = gradc;
    }
    const int nclear = NEWTON_PAIR ? nall : nlocal;
    for (int k = 0; k < nclear; k++) gc[k][0] = gc[k][1] = gc[k][2] = gc[k][3] = 0.0;
  }

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  // per-chunk pair buffers (pass 1 -> 2 -> 3)
  constexpr int CHUNK = 64;
  alignas(64) int jb[CHUNK];
  alignas(64) double dxb[CHUNK], dyb[CHUNK], dzb[CHUNK];
  alignas(64) double fxb[CHUNK], fyb[CHUNK], fzb[CHUNK], dri[CHUNK], drj[CHUNK];
  alignas(64) double gwi[CHUNK], gwj[CHUNK], dvi[CHUNK], dvj[CHUNK];    // shifting only

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const Particle &pi = part[i];
    const double xi = pos[i].x[0], yi = pos[i].x[1], zi = pos[i].x[2];
    const double vxi = pi.v[0], vyi = pi.v[1], vzi = pi.v[2];
    const double Pi = pi.P, irhoi = pi.irho, mi = pi.m, pari = pi.vpar;
    const int ti = pi.type;
    const double vi = mi * irhoi;    // volume, shifting
    [[maybe_unused]] const double *Li = nullptr;
    [[maybe_unused]] double negPi = 0.0;
    if constexpr (KgcP::enabled) Li = Lm[i].a;
    if constexpr (TensileP::enabled) negPi = MonaghanTensile::neg(Pi);
    double fxi = 0.0, fyi = 0.0, fzi = 0.0, drhoi = 0.0;
    double gci[4] = {0.0, 0.0, 0.0, 0.0};
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int j0 = 0; j0 < jnum; j0 += CHUNK) {
      const int j1 = std::min(jnum, j0 + CHUNK);

      // pass 1: compact the indices of the pairs inside the support
      const int n = compact_support(jlist, j0, j1, pos, xi, yi, zi, cut2, jb);

      // pass 2: the pair terms, one line per term
      for (int k = 0; k < n; k++) {
        const int j = jb[k];
        const Particle &pj = part[j];
        PairGeom g;
        g.dx[0] = xi - pos[j].x[0];
        g.dx[1] = yi - pos[j].x[1];
        g.dx[2] = zi - pos[j].x[2];
        g.rsq = g.dx[0] * g.dx[0] + g.dx[1] * g.dx[1] + g.dx[2] * g.dx[2];
        g.r = std::sqrt(g.rsq);
        g.F = W.F(g.r);

        const double vij[3] = {vxi - pj.v[0], vyi - pj.v[1], vzi - pj.v[2]};
        const double irr = irhoi * pj.irho;
        const double mimj = mi * pj.m;

        if constexpr (Shift::enabled) {
          dxb[k] = g.dx[0];
          dyb[k] = g.dx[1];
          dzb[k] = g.dx[2];
        }
        if constexpr (Shift::enabled) {    // grad C and div r, volumes V = m / rho (walls too)
          const double gw = shift.weight(W.w(g.r)) * g.F;
          const double divr = -g.rsq * g.F;
          const double vj = pj.m * pj.irho;
          gwi[k] = vj * gw;
          gwj[k] = vi * gw;
          dvi[k] = vj * divr;
          dvj[k] = vi * divr;
        }

        if constexpr (Wall::enabled) {
          // fluid-wall pair (wall-wall pairs are excluded): the wall policy's terms instead;
          // a branch, so instances with walls run pass 2 scalar
          if (pi.kind | pj.kind) {
            const bool iwall = pi.kind;
            const Particle &pf = iwall ? pj : pi;
            const Particle &pw = iwall ? pi : pj;
            const double s = iwall ? -1.0 : 1.0;    // x_f - x_b = s (x_i - x_j)
            PairGeom gf = g;
            gf.dx[0] = s * g.dx[0];
            gf.dx[1] = s * g.dx[1];
            gf.dx[2] = s * g.dx[2];
            const double vfb[3] = {s * vij[0], s * vij[1], s * vij[2]};
            // a wall pushes and never pulls (fix sphcast/wall tension no, the default): the
            // fluid's tension (P < pb) is left out of the wall term, or metal stretched below
            // rho0 (a falling stream) is drawn into it; tension yes keeps it (Adami's form)
            const WallTerms t =
                wall.terms(visc, gf, vfb, pf.m, pw.m, std::max(pf.P, pfloor), pw.P, pf.vpar,
                           pw.vpar, pf.irho, pw.irho, iwall ? i : j, pf.v);
            // force on i: +t.f if i is the fluid, -t.f if i is the wall
            fxb[k] = s * t.f[0];
            fyb[k] = s * t.f[1];
            fzb[k] = s * t.f[2];
            dri[k] = iwall ? 0.0 : t.drho;
            drj[k] = iwall ? t.drho : 0.0;
            continue;
          }
        }

        double Pti = Pi;    // P_i, plus the tensile correction's artificial pressure
        if constexpr (TensileP::enabled)
          Pti += tens.pressure(negPi + MonaghanTensile::neg(pj.P), W.w(g.r));
        double fp = mimj * pressure_factor(g, Pti, pj.P, irr);    // along x_ij (or L x_ij)
        double fv = 0.0;                                            // along v_ij
        if constexpr (!KgcP::enabled) {
          if constexpr (Visc::enabled)
            visc.add(g, vij, pari, pj.vpar, irhoi, pj.irho, mimj, fp, fv);
          fxb[k] = fp * g.dx[0] + fv * vij[0];
          fyb[k] = fp * g.dx[1] + fv * vij[1];
          fzb[k] = fp * g.dx[2] + fv * vij[2];
          const double cont = continuity(g, vij);
          dri[k] = pj.m * cont;
          drj[k] = mi * cont;
        } else {    // kgc: pressure along (L_i + L_j)/2 x_ij, continuity with L_i (L_j for j)
          double fa = 0.0;    // the viscosity's part along x_ij, uncorrected
          if constexpr (Visc::enabled)
            visc.add(g, vij, pari, pj.vpar, irhoi, pj.irho, mimj, fa, fv);
          double ci[3], cj[3];
          Kgc::apply(Li, g.dx, ci);
          Kgc::apply(Lm[j].a, g.dx, cj);
          const double hp = 0.5 * fp;
          fxb[k] = hp * (ci[0] + cj[0]) + fa * g.dx[0] + fv * vij[0];
          fyb[k] = hp * (ci[1] + cj[1]) + fa * g.dx[1] + fv * vij[1];
          fzb[k] = hp * (ci[2] + cj[2]) + fa * g.dx[2] + fv * vij[2];
          dri[k] = pj.m * ((vij[0] * ci[0] + vij[1] * ci[1] + vij[2] * ci[2]) * g.F);
          drj[k] = mi * ((vij[0] * cj[0] + vij[1] * cj[1] + vij[2] * cj[2]) * g.F);
        }
        if constexpr (Diff::enabled) {    // delta-SPH density diffusion
          const double rhoi = 1.0 / irhoi, rhoj = 1.0 / pj.irho;
          const double gx = diff.gdot(g.dx);    // g . x_ij (fourtakas)
          dri[k] += diff.term(rhoi, rhoj, g.F, pj.m * pj.irho, gx, ti);
          drj[k] += diff.term(rhoj, rhoi, g.F, mi * irhoi, -gx, pj.type);
        }
      }

      // pass 3: sums into i and the scatter to j, in list order
      for (int k = 0; k < n; k++) {
        const int j = jb[k];
        const double fx = fxb[k], fy = fyb[k], fz = fzb[k];
        fxi += fx;
        fyi += fy;
        fzi += fz;
        drhoi += dri[k];
        if constexpr (Shift::enabled) {
          gci[0] += gwi[k] * dxb[k];
          gci[1] += gwi[k] * dyb[k];
          gci[2] += gwi[k] * dzb[k];
          gci[3] += dvi[k];
          if (NEWTON_PAIR || j < nlocal) {
            gc[j][0] -= gwj[k] * dxb[k];
            gc[j][1] -= gwj[k] * dyb[k];
            gc[j][2] -= gwj[k] * dzb[k];
            gc[j][3] += dvj[k];
          }
        }
        if (NEWTON_PAIR || j < nlocal) {
          f[3 * j] -= fx;
          f[3 * j + 1] -= fy;
          f[3 * j + 2] -= fz;
          drho[j] += drj[k];
        }
        if (EVFLAG)    // x_ij recomputed (the same bits as pass 2's): no store in pass 2
          ev_tally_xyz(i, j, nlocal, NEWTON_PAIR, 0.0, 0.0, fx, fy, fz, xi - pos[j].x[0],
                       yi - pos[j].x[1], zi - pos[j].x[2]);
      }
    }
    f[3 * i] += fxi;
    f[3 * i + 1] += fyi;
    f[3 * i + 2] += fzi;
    drho[i] += drhoi;
    if constexpr (Shift::enabled) {
      gc[i][0] += gci[0];
      gc[i][1] += gci[1];
      gc[i][2] += gci[2];
      gc[i][3] += gci[3];
    }
  }

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ---------------------------------------------------------------------- */

double PairSPHCast::memory_usage()
{
  double bytes = Pair::memory_usage();
  bytes += (double) sizeof(Particle) * part_.capacity();
  bytes += (double) sizeof(Position) * pos_.capacity();
  bytes += 4.0 * sizeof(double) * nmax_gradc;
  bytes += (double) sizeof(KgcMatrix) * nmax_kgc;
  return bytes;
}

/* ---------------------------------------------------------------------- */

int PairSPHCast::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  if (comm_stage == COMM_KGC) {
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < 6; k++) buf[m++] = kgcm[i].a[k];
    return m;
  }
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 4; k++) buf[m++] = gradc[i][k];
  return m;
}

void PairSPHCast::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  if (comm_stage == COMM_KGC) {
    for (int i = 0; i < n; i++) {
      const int j = list[i];
      for (int k = 0; k < 6; k++) kgcm[j].a[k] += buf[m++];
    }
    return;
  }
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    for (int k = 0; k < 4; k++) gradc[j][k] += buf[m++];
  }
}

/* kgc: L of the owned particles to their ghosts (L does not change under a periodic shift) */

int PairSPHCast::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 6; k++) buf[m++] = kgcm[list[i]].a[k];
  return m;
}

void PairSPHCast::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) kgcm[i].a[k] = buf[m++];
}
