/* -*- c++ -*- ----------------------------------------------------------
   sphcast: compute sphcast/fill, casting metrics of a mould fill (fill fraction, metal
   mass inside, free-surface speeds, particles outside the mould, first arrival of the metal
   at each wall particle). See docs/compute_sphcast_fill.md.
------------------------------------------------------------------------- */

#ifndef LMP_COMPUTE_SPHCAST_FILL_H
#define LMP_COMPUTE_SPHCAST_FILL_H

#include "compute.h"
#include "sphcast_kernels.h"

#include <string>

namespace LAMMPS_NS {

class ComputeSPHCastFill : public Compute {
 public:
  ComputeSPHCastFill(class LAMMPS *, int, char **);
  ~ComputeSPHCastFill() override;
  void init() override;
  void compute_vector() override;
  void compute_peratom() override;
  double memory_usage() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;

  enum { NVEC = 8 };

 protected:
  double volume;           // cavity volume
  double vcrit;            // critical free-surface speed
  double surface;          // div r below this: free surface
  double arrival_r;        // metal within this distance of a wall particle: it has arrived
  int arrival_set;         // arrival_r given by the deck
  std::string region_id;   // cavity region (empty: none)
  class Region *region;
  std::string speed_region_id;    // free-surface speed metrics only in here (empty: all)
  class Region *speed_region;
  int wallgroup, wallbit;  // -1: no wall group (no arrival times)
  std::string fix_id;      // internal fix property/atom holding the arrival times
  int idx_time, idx_flag;  // its custom per-atom vectors
  double h;                // smoothing length of pair sphcast
  const double *rho0;      // per-type rest density of pair sphcast
  sphcast::KernelKind kernel;

  class NeighList *list;   // pair sphcast's half list
  class Pair *pair;
  double **acc;            // per evaluation: div r, arrived (owned and ghost)
  int nmax_acc;
  bigint evaluated;        // timestep of the last evaluation
  int nmax;
  double vec[NVEC];

  void evaluate();
  template <class Kernel> void divergence();
};

}    // namespace LAMMPS_NS

#endif
