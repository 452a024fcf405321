/* -*- c++ -*- ----------------------------------------------------------
   sphcast: fix sphcast/wall, dummy-particle walls whose pressure is interpolated from the
   fluid by CSPM (Shepard) with the hydrostatic Taylor term. See docs/fix_sphcast_wall.md.
   Three files: fix_sphcast_wall.cpp (the wall pressure, the pairs, communication and
   restart), fix_sphcast_wall_lattice.cpp (the wall lattice, normals and surface layer),
   fix_sphcast_wall_guard.cpp (the penetration guard).
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPHCAST_WALL_H
#define LMP_FIX_SPHCAST_WALL_H

#include "fix.h"
#include "sphcast_gravity.h"
#include "sphcast_views.h"

#include <vector>

namespace LAMMPS_NS {

class FixSPHCastWall : public Fix, public sphcast::WallSource {
 public:
  FixSPHCastWall(class LAMMPS *, int, char **);
  ~FixSPHCastWall() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void pre_force(int) override;
  void initial_integrate(int) override;
  double compute_vector(int) override;
  void *extract(const char *, int &) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;
  const std::vector<int> *pair_atoms() const override;
  sphcast::WallView wall_view() const override
  {
    return {model, noslip, approach, tension, normal, vtilde};
  }

  enum { MODEL_PAPER = 0, MODEL_ADAMI = 1 };
  // what pack/unpack_forward_comm and pack/unpack_reverse_comm move
  enum { COMM_NORMALS = 0, COMM_STATE = 1 };
  enum { REV_SUMS = 0, REV_GUARD = 1 };

 protected:
  int fluidgroup, fluidbit;
  int model, noslip, approach;
  int tension;    // 1: the fluid's tension enters the fluid-wall pressure term (walls may pull)
  int normals_auto;
  std::string normals_name;
  double vwall[3];
  int moving;

  double **normal;     // per-atom unit normal into the fluid (owned: migrates; ghosts: comm)
  double *surf;        // per atom: 1 for a first-layer wall particle (guard; 2 in a concave corner
                       // with guard/corners yes), migrates too
  int nmax_normal;
  double **sums;       // per step: sum V W, sum V W P_b|j, sum V W v_j (3), listed pairs
  double **vtilde;     // velocity used for the wall in the viscous term (no-slip)
  int nmax_step;
  int normals_ready;
  int comm_mode;

  class PairSPHCast *pair;
  sphcast::GravityTracker gravity_;    // g of fix gravity (the last force call's at setup)
  int in_setup;
  bigint list_built;
  std::vector<int> pw_, pf_;    // wall-fluid pairs of the pair's half list (wall, fluid)
  std::vector<int> needed_;     // the wall particles of those pairs (owned and ghost)
  std::vector<int> fneeded_;    // the fluid particles of those pairs (owned and ghost)
  std::vector<int> active_;     // owned wall particles with a fluid pair on any rank
  std::vector<int> pidx_;       // atoms pair sphcast packs (see pair_atoms())
  std::vector<char> mark_;
  std::vector<int> widx_, fidx_;    // build scratch: position of an atom in needed_ / fneeded_
  // the pairs grouped by wall particle (CSR, in needed_ order, each wall's pairs in list
  // order): wfl_[wstart_[u] .. wstart_[u+1]) are indices into fneeded_ / frec_
  std::vector<int> wstart_, wfl_;
  struct FluidRec {
    double x[3], vol, P, rho, v[3];
  };
  std::vector<FluidRec> frec_;    // per step: the fluid particles of the pairs, packed
  std::vector<int> gtouched_;    // guard: the rows of guardbuf written this step
  std::vector<int> gw_, gf_;      // guard: the pairs that can come within 1.25 dx before the next build
  int full_step;                // a build or setup step: clear and set every wall particle

  int guard;              // guard yes|F: fluid put back onto the plane F dx above the nearest
  double guard_frac;      // wall particle's centre (normal n_b) when it is below it
  int guard_corners;      // guard/corners yes: the concave-corner rule (surf = 2 there)
  double guard_dx;        // the wall's particle spacing (at the first setup)
  bigint nguard;          // corrections so far (f_ID[1])
  // guardbuf per atom: [0] a surface wall particle within 0.75 dx, [1] how many within 1.25 dx
  // have it above their plane, [2..6] r2, s, n of the nearest, [7] a concave-corner surface
  // wall particle within 1.25 dx, [8..11] s and n of the one it is lowest below
  static constexpr int GUARD_COLS = 12;
  int guard_cols;         // the columns in use: GUARD_COLS with guard/corners, else 7
  double **guardbuf;
  int nmax_guard;
  int rev_mode;
  int kgc;                // kgc yes: P_b by the first-order (linear) CSPM fit, else Shepard
  int nsum;               // columns of sums: 6, or NSUM_KGC with kgc (the fit's moments)
  enum { NSUM_KGC = 18 };
  static constexpr double KGC_MIN = 1.0e-3;    // smallest eigenvalue of the fit matrix / S
  static constexpr double KGC_SMIN = 0.05;     // smallest sum V W for the fit
  bigint kgc_used, kgc_tried;    // this rank: wall particles set by the fit, and tried

  void build_pairs();
  void set_normals();
  void auto_normals();
  template <class Kernel, bool KGC> void interpolate();
  double linear_fit(const double *, double);
  void grow_step_arrays();
  void guard_step();
  void set_surface();
};

}    // namespace LAMMPS_NS

#endif
