/* -*- c++ -*- ----------------------------------------------------------
   sphcast: pair_style sphcast, the paper's weakly compressible SPH fluid.
   See docs/pair_sphcast.md.
------------------------------------------------------------------------- */

#ifndef LMP_PAIR_SPHCAST_H
#define LMP_PAIR_SPHCAST_H

#include "pair.h"

#include "sphcast_gravity.h"
#include "sphcast_kernels.h"
#include "sphcast_views.h"

#include <vector>

namespace sphcast {    // the policies (sphcast_physics.h)
struct NoViscosity;
struct LaminarViscosity;
struct ArtificialViscosity;
struct NoDiffusion;
struct MolteniDiffusion;
struct FourtakasDiffusion;
struct KgcMatrix;
}    // namespace sphcast

namespace LAMMPS_NS {

class PairSPHCast : public Pair {
 public:
  PairSPHCast(class LAMMPS *);
  ~PairSPHCast() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;

  // What the other sphcast styles read of the fluid model: the kernel, the one h, the
  // per-type rest density and EOS (ntypes + 1 entries, valid after init_style)
  struct Model {
    sphcast::KernelKind kernel;
    double h;
    const double *rho0, *B, *c0, *mu;
    double gamma, pb;
  };
  Model model() const
  {
    return {kernel_kind == KERNEL_WENDLAND ? sphcast::KernelKind::WENDLAND
                                           : sphcast::KernelKind::CUBIC,
            h_global, rho0, B, c0, mu, gamma, pb};
  }
  // per type (ntypes + 1 entries, set in init_style): every atom of the type is a wall
  // particle of fix sphcast/wall; such type pairs are never listed
  const std::vector<int> &wall_only_types() const { return wall_only; }

  // per-type fluid properties (ntypes + 1 entries), read by the sphcast fixes
  double *rho0, *c0, *mu, *B;
  double gamma, pb;
  double h_global;    // the one smoothing length all interacting types share

  // shifting support, requested by fix sphcast/integrate shift: grad C (3) and div r (1)
  int shift_on;
  double shift_dx;        // particle spacing used in the anti-clumping weight
  const double *shift_dx_ptr;    // owned by the fix
  double **gradc;

  // the kernel sums of fix sphcast/integrate's reinit over this step's list, from the
  // positions packed by this step's compute() (packed_step), 6 per particle: sum m W,
  // sum W, sum W (x_j - x_i) (3) and, only if shepard (reinit/target shepard), sum (m / rho) W
  // (the Shepard volume; left untouched otherwise); returns W(0)
  double reinit_sums(double **ks, int groupbit, bool shepard);
  // sum of W(|n| a) over the simple cubic lattice n in Z^dim of spacing a (n = 0 included):
  // the kernel sum per unit mass of a lattice at rest, the reference of reinit/lattice
  double lattice_sum(double a) const;
  bigint packed_step;
  struct alignas(32) Position {    // packed per step (see part_ below)
    double x[3];
    double pad;
  };

 protected:
  enum { KERNEL_CUBIC = 0, KERNEL_WENDLAND = 1 };
  enum { VISC_NONE = 0, VISC_LAMINAR = 1, VISC_ARTIFICIAL = 2 };
  enum { DIFF_NONE = 0, DIFF_MOLTENI = 1, DIFF_FOURTAKAS = 2 };
  int kernel_kind, visc_kind;
  double visc_alpha;    // viscosity artificial ALPHA
  int diff_kind;
  double diff_delta;
  // corrections (keywords kgc, tensile): a dispatch axis {none, kgc, tensile, both}
  int kgc_on, tensile_on, tensile_n;
  double tensile_eps, tensile_dx;
  sphcast::KgcMatrix *kgcm;    // L per particle, owned + ghost (M while it is summed)
  int nmax_kgc;
  int kgc_ncorr;               // owned particles of the last step with L != I (s > 0)
  enum { COMM_SHIFT = 0, COMM_KGC = 1 };
  int comm_stage;              // what pack/unpack_reverse_comm move
  double *rho0_B;       // per type rho0 / B (diffusion fourtakas)
  double **hpair;    // h per type pair as given by pair_coeff (checked to be one value)

  // per-particle quantities packed once per step (owned + ghost) instead of six scattered
  // arrays: the positions alone (32 bytes, read for every list entry) and the rest in one
  // cache line (read only for the pairs inside the support)
  struct alignas(64) Particle {
    double v[3];
    double P, irho, m;
    double vpar;    // the viscosity policy's parameter: mu (laminar), c0 (artificial)
    int kind;       // 1 for a wall particle of fix sphcast/wall, else 0
    int type;
  };
  std::vector<Position> pos_;
  std::vector<Particle> part_;

  void allocate();
  void precompute();
  template <class Kernel, bool SHEP> double kernel_sums(double **, int);
  template <bool SHEP> double reinit_sums_k(double **, int);
  template <class Kernel> double lattice_sum_k(double a) const;
  int nmax_gradc;

  // dummy-particle walls, supplied by fix sphcast/wall
  class Fix *wallfix;
  sphcast::WallSource *wallsrc;
  int wall_model, wall_noslip, wall_approach, wall_tension, wallbit;
  std::vector<int> wall_only;    // per type: every atom of it is a wall particle (at init)
  bool warned_exclude = false;    // the redundant-exclusion warning, once
  bool warned_norm = false;       // the gradient-normalisation warning, once per pair_style

  // g of fix gravity for the hydrostatic part of diffusion fourtakas, read as
  // fix sphcast/wall reads it (sphcast_gravity.h)
  sphcast::GravityTracker gravity_;

  // the policies' parameters, set once per compute()
  void init_policy(sphcast::NoViscosity &) {}
  void init_policy(sphcast::LaminarViscosity &) {}
  void init_policy(sphcast::ArtificialViscosity &);
  void init_policy(sphcast::NoDiffusion &) {}
  void init_policy(sphcast::MolteniDiffusion &);
  void init_policy(sphcast::FourtakasDiffusion &);
  double diffusion_coef();

  // the hot loop; EVFLAG and NEWTON_PAIR are runtime flags (one predicted branch per pair in
  // the sums pass), not template parameters, which keeps the instance count at 864
  template <class Kernel, class Visc, class Shift, class Diff, class Wall, class Corr>
  void eval(const Wall &);
  template <class Kernel> void kgc_matrices();
};

}    // namespace LAMMPS_NS

#endif
