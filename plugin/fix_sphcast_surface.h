/* -*- c++ -*- ----------------------------------------------------------
   sphcast: fix sphcast/surface, surface tension of a free surface by a continuum surface
   force (CSF) with sigma per atom type. See docs/fix_sphcast_surface.md.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPHCAST_SURFACE_H
#define LMP_FIX_SPHCAST_SURFACE_H

#include "fix.h"

namespace LAMMPS_NS {

class FixSPHCastSurface : public Fix {
 public:
  FixSPHCastSurface(class LAMMPS *, int, char **);
  ~FixSPHCastSurface() override;
  int setmask() override;
  void init() override;
  void init_list(int, class NeighList *) override;
  void setup(int) override;
  void post_force(int) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;

  // the surface weight ramps from 0 to 1 between these values of |grad c| h, times a ramp
  // from 0 to 1 as the colour c falls from C_HI to C_LO (c = 1 inside the liquid)
  static constexpr double SURF_LO = 0.1, SURF_HI = 0.3;
  static constexpr double C_HI = 0.95, C_LO = 0.85;
  // a surface particle whose tangential moment is below this gets no curvature of its own
  static constexpr double TMIN = 0.05;

 protected:
  double *sigma;    // per type (ntypes + 1), N/m; 0: no force on that type
  class PairSPHCast *pair;
  class NeighList *list;
  double dx;    // mean particle spacing (m / rho0)^(1/d) of the group, set at init

  int nmax;
  double **gradc;    // grad c = sum_j V_j grad_i W_ij over the group (points into the liquid),
                     // and [3] the colour c = sum_j V_j W_ij
  double *omega;     // surface weight in [0,1] from |grad c| h and c
  double *kappa;     // curvature of a surface particle (valid where wkap > 0)
  double *wkap;      // its weight in the curvature near the surface: omega, or 0 (no curvature)
  double *vol;       // V = m / rho of the group's particles (0 outside it), owned and ghost
  double **acc;      // per-pass sums of the owned particles
  double **out;      // per-atom output: curvature used, wkap, outward unit normal (3)
  int comm_mode;

  void grow();
  template <class Kernel, int DIM> void compute_force();
};

}    // namespace LAMMPS_NS

#endif
