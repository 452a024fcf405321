/* -*- c++ -*- ----------------------------------------------------------
   sphcast: fix sphcast/integrate, leap-frog (kick-drift-kick) of v, rho, x with an
   optional CFL-adaptive time step. See docs/fix_sphcast_integrate.md.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPHCAST_INTEGRATE_H
#define LMP_FIX_SPHCAST_INTEGRATE_H

#include "fix.h"
#include "sphcast_views.h"

namespace LAMMPS_NS {

class FixSPHCastIntegrate : public Fix, public sphcast::ShiftSource {
 public:
  sphcast::ShiftView shift_view() const override { return {shift_on != 0, &shift_dx}; }
  FixSPHCastIntegrate(class LAMMPS *, int, char **);
  ~FixSPHCastIntegrate() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void pre_force(int) override;
  void setup(int) override;
  void initial_integrate(int) override;
  void final_integrate() override;
  void end_of_step() override;
  void reset_dt() override;
  double compute_vector(int) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;
  void *extract(const char *, int &) override;

  void write_restart(FILE *) override;
  void restart(char *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override { return 2; }
  int maxsize_restart() override { return 2; }

  // per atom; a fix that creates atoms between the two half steps sets them (fix sphcast/inlet)
  double *rho_half;    // rho(t + dt/2) between the two kicks (migrates with the atom)
  double *rho_star;    // the density predictor the last forces were computed with

 protected:
  double dtv, dtf;
  int have_state;      // 1 once a step was taken: setup then recomputes those same forces
  int comm_rho;        // forward comm of rho as well as vest

  // adaptive step
  int adaptive;
  double c_cfl, c_force, c_visc, dt_max, dt_min;
  const double *rho0, *c0, *mu;    // per type, from pair sphcast
  double h;

  // particle shifting (opt-in)
  int shift_on;
  double shift_A, shift_dx, shift_surface;
  int shift_dx_pending;    // the group was empty at init: find dx at the first step with particles
  void find_shift_dx();
  class PairSPHCast *pair;
  void shift_positions();

  // interior density re-initialisation (opt-in): rho relaxed towards the kernel sum
  int reinit_on;
  double reinit_theta, reinit_eps, reinit_floor;
  int reinit_every;
  int reinit_surface;     // reinit/surface yes: the surface particles too, up to F rho0 only
  int reinit_shepard;     // reinit/target: 0 kernel, 1 shepard (the Shepard mean), 2 complete
  int reinit_lattice;     // reinit/lattice yes: S divided by the kernel sum of a lattice at rest
  double *reinit_lat;     // per type: a^dim sum_n W(|n| a), a = (m / rho0)^(1/dim); 1 if off
  int reinit_lat_pending; // per-atom masses and an empty group at init: found at the first reinit
  void reinit_lattice_sums();
  int nmax_sum;
  double **rsum;    // per owned + ghost atom: kernel sum, W sum, first moment (3), Shepard volume sum
  void reinit_density();

  bigint vec_step;
  double vec[4];
  void update_vector();
  double adaptive_dt();
};

}    // namespace LAMMPS_NS

#endif
