/* -*- c++ -*- ----------------------------------------------------------
   sphcast: compute sphcast/probe, gauges placed the way experiments place them: the
   pressure, velocity and density at given points and the free-surface level along given
   lines, by kernel interpolation over the fluid. See docs/compute_sphcast_probe.md.
------------------------------------------------------------------------- */

#ifndef LMP_COMPUTE_SPHCAST_PROBE_H
#define LMP_COMPUTE_SPHCAST_PROBE_H

#include "compute.h"

#include <array>
#include <vector>

namespace LAMMPS_NS {

class ComputeSPHCastProbe : public Compute {
 public:
  ComputeSPHCastProbe(class LAMMPS *, int, char **);
  ~ComputeSPHCastProbe() override;
  void init() override;
  void compute_array() override;
  void compute_vector() override;
  double memory_usage() override;

  enum { NCOL = 6 };    // p, vx, vy, vz, rho, Shepard sum

 protected:
  struct Level {
    double x0[3];    // the line's start
    int axis;        // 0, 1, 2: the line runs along +axis
    double length;
  };
  std::vector<std::array<double, 3>> points;
  std::vector<Level> levels;
  double spacing;     // the level lines' sample spacing (0: h / 5)
  double h;
  class PairSPHCast *pair;
  std::vector<double> buf, sums;    // per-evaluation sums (points, then level samples)

  void evaluate_points();
  void evaluate_levels();
};

}    // namespace LAMMPS_NS

#endif
