/* -*- c++ -*- ----------------------------------------------------------
   sphcast: g of fix gravity as the sphcast styles read it (pair sphcast for the hydrostatic
   part of diffusion fourtakas, fix sphcast/wall for the Taylor term of its pressure).

   fix gravity sets its gvec in its post_force, so during a run gvec holds the value of the
   previous step. At setup it may not be set yet (a variable magnitude is evaluated in
   post_force only), so a force call at setup uses the g of the last force call when there
   was one (a continued run or a restart then recomputes exactly the forces of the last step)
   and g = 0 for the very first force call of a simulation. The last g travels in the
   restart file of the style that writes it (pack/unpack).
------------------------------------------------------------------------- */

#ifndef SPHCAST_GRAVITY_H
#define SPHCAST_GRAVITY_H

#include "fix.h"
#include "modify.h"

namespace sphcast {

class GravityTracker {
 public:
  // at init: the gvec of the last fix gravity (as LAMMPS applies all, the last one wins
  // here; decks have one). Returns false when there is none (g = 0).
  bool find(LAMMPS_NS::Modify *modify)
  {
    gvec_ = nullptr;
    for (auto &ifix : modify->get_fix_by_style("^gravity")) {
      int dim;
      gvec_ = (double *) ifix->extract("gvec", dim);
    }
    return gvec_ != nullptr;
  }

  // g for this force call; setup: at a setup force call (recomputes the last one's forces)
  void get(bool setup, double *g)
  {
    g[0] = g[1] = g[2] = 0.0;
    if (setup) {
      if (have_)
        for (int k = 0; k < 3; k++) g[k] = last_[k];
      return;
    }
    if (gvec_)
      for (int k = 0; k < 3; k++) g[k] = gvec_[k];
    for (int k = 0; k < 3; k++) last_[k] = g[k];
    have_ = true;
  }

  // restart: 4 doubles (have, g of the last force call)
  static constexpr int NPACK = 4;
  void pack(double *buf) const
  {
    buf[0] = have_ ? 1.0 : 0.0;
    for (int k = 0; k < 3; k++) buf[1 + k] = last_[k];
  }
  void unpack(const double *buf)
  {
    have_ = buf[0] != 0.0;
    for (int k = 0; k < 3; k++) last_[k] = buf[1 + k];
  }

 private:
  double *gvec_ = nullptr;    // acceleration of fix gravity (nullptr: none)
  double last_[3] = {0.0, 0.0, 0.0};
  bool have_ = false;
};

}    // namespace sphcast

#endif
