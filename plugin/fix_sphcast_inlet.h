/* -*- c++ -*- ----------------------------------------------------------
   sphcast: fix sphcast/inlet, injects fluid through a rectangular or circular patch at a
   prescribed velocity or volumetric flow rate. See docs/fix_sphcast_inlet.md.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPHCAST_INLET_H
#define LMP_FIX_SPHCAST_INLET_H

#include "fix.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixSPHCastInlet : public Fix {
 public:
  FixSPHCastInlet(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void end_of_step() override;
  void initial_integrate(int) override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void setup(int) override;

 protected:
  int itype;
  double dx;
  int shape;                  // SHAPE_RECT or SHAPE_DISC
  double centre[3], nrm[3];   // patch centre, unit inflow direction
  double t1[3], t2[3];        // in-plane lattice axes
  double size1, size2;
  int flow_mode;              // 1: flow Q given, 0: velocity V given
  double vel, flow;           // V along nrm and Q = V N dx^2 (both set either way)
  // rate from an equal-style variable (v_NAME): re-evaluated at the end of every step
  std::string rate_var;
  int ivar;
  // the schedule runs on the distance travelled along n: s_ref up to time t_ref, then at vel
  // (a hold takes s_ref back); layer k is due when it reaches k dx
  double s_ref, t_ref;
  double t_end;                     // variable rate with until/time: no travel after it
  double travel(double t) const;    // distance travelled at time t
  void advance_rate();              // variable rate: s_ref to now, the rate evaluated anew
  double until_volume, until_time;    // < 0: no limit
  double rho_in;              // density of the new particles (< 0: rho0 of the type)
  int rho_given;

  std::vector<double> patch;    // in-plane offsets (s1, s2) of the layer's lattice points
  bigint max_layers;            // layers allowed by until/volume and until/time (-1: none)

  // schedule and counters (restart)
  double t0;            // time at which the schedule starts (fix definition)
  bigint layers_done;
  bigint ninjected;
  double mass_injected;
  int warned_lost;
  double held;          // time the pour was held back by metal in front of the patch
  bigint nheld;         // steps held
  int warned_held;
  double foot_r1, foot_r2;      // footprint of the patch: half sizes (rect) or radius (disc)

  bool blocked(double dmax) const;

  // inflow buffer (opt-in): the next nbuffer layers exist upstream of the patch as particles
  // of the group ID_buffer, moved at V and not integrated, so that a particle crossing the
  // patch has a full kernel
  int nbuffer;
  int bufbit;
  bigint layers_made;    // layers created, the buffer's included
  int frozen;            // the pour is held: the buffer stands still
  bigint layers_to_make(double t) const;
  bigint create(bigint kfirst, bigint klast, double t, int asbuffer);
  bigint convert();

  double current_time() const;
  bigint layers_due(double t) const;
  void inject();
  void schedule_next();
};

}    // namespace LAMMPS_NS

#endif
