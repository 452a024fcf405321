/* -*- c++ -*- ----------------------------------------------------------
   sphcast: fix sphcast/thermal, temperature, conduction, heat loss to the mould, latent
   heat and solid fraction of the metal (the mush stiffens and stops). See
   docs/fix_sphcast_thermal.md.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SPHCAST_THERMAL_H
#define LMP_FIX_SPHCAST_THERMAL_H

#include "fix.h"
#include "sphcast_kernels.h"

#include "sphcast_thermal.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixSPHCastThermal : public Fix {
 public:
  FixSPHCastThermal(class LAMMPS *, int, char **);
  ~FixSPHCastThermal() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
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
  void write_restart(FILE *) override;
  void restart(char *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override { return 2; }
  int maxsize_restart() override { return 2; }
  double memory_usage() override;

  enum { WALL_NONE = 0, WALL_HTC = 1, WALL_PERFECT = 2 };

 protected:
  sphcast::Enthalpy enth;
  sphcast::MushViscosity mush;
  double T0;                 // pour temperature: the start value and that of new particles
  std::string init_var;      // atom-style variable for the start temperature (or empty)
  int init_done;             // 1 once the start field was set (kept in the restart)
  double k;                  // conductivity (W/m/K)
  int wall_mode;
  std::string wall_name;
  int wallgroup, wallbit;
  double Twall, htc;
  int stop_on;               // hold particles with fs >= mush.fs_max
  int visc_on;               // mush viscosity
  double dx_user, dx;        // lattice spacing of the wall-area weight
  double area_norm;          // Lambda: a_ib = V_i V_b W_ib / Lambda (flat lattice exact)

  double *H;                 // enthalpy per mass (owned: migrates, restart; ghosts: comm)
  double **out;              // per atom: T, fs (owned and ghost, after each update)
  double *acc;               // heat (W) per atom during a step, then 3 force values
  int nmax_acc;
  int comm_mode;             // reverse: 1 (heat) or 3 (force) values per atom
  double elapsed;            // time since the last heat update (every N)
  double q_now, q_total;     // heat flow to the mould (W) and its time integral (J)
  int any_mush;              // some particle (any rank) has fs > 0
  bigint vec_step;
  double vec[9];

  // per particle (owned + ghost), packed once per heat update for the pair loop
  enum { KIND_METAL = 1, KIND_WALL = 4, KIND_OTHER = 16 };
  struct alignas(64) HeatPart {
    double x[3];
    double T, V, V0;    // temperature, m/rho, m/rho0
    int kind;
  };
  std::vector<HeatPart> pk_;
  struct alignas(64) ViscPart {
    double x[3], v[3];
    double m, irho0, mup;    // mass, 1/rho0, the extra viscosity mu (r(fs) - 1)
    int metal;
  };
  std::vector<ViscPart> vk_;

  class PairSPHCast *pair;
  sphcast::KernelKind kernel;
  int dim;

  void update_out(int n);
  void heat_step(double dt);
  void mush_forces();
  void check_post_force_order();
  template <class Kernel, int WALL> void heat_loop();
  template <class Kernel> void visc_loop();
  template <class Kernel> void image_loop();
  void image_temperatures();
  template <class Kernel> double lattice_norm(double h, double d) const;
  void set_start_field();
  void grow_acc(int ncols);
};

}    // namespace LAMMPS_NS

#endif
