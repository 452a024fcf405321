/* -*- c++ -*- ----------------------------------------------------------
   sphcast: the thermal model's pieces (fix sphcast/thermal), header-only, no LAMMPS
   includes. See docs/fix_sphcast_thermal.md.
------------------------------------------------------------------------- */

#ifndef SPHCAST_THERMAL_H
#define SPHCAST_THERMAL_H

#include <algorithm>
#include <cmath>

namespace sphcast {

/* Enthalpy per unit mass with the latent heat released linearly between liquidus and
   solidus (the "equivalent specific heat" / lever-free linear mush of e.g. Voller &
   Prakash 1987, Int. J. Heat Mass Transfer 30:1709, with a linear liquid fraction):
     f_l(T) = clamp((T - Ts)/(Tl - Ts), 0, 1),      f_s = 1 - f_l
     H(T)   = cp (T - Ts) + L f_l(T)                (H = 0: all solid at the solidus)
   H is the state variable; T(H) and f_s(H) are its inverse. Tl == Ts (a pure metal) is
   allowed: the melting plateau is then 0 < H < L at T = Tm, where f_l = H / L. */
struct Enthalpy {
  double cp = 1100.0, L = 3.89e5, Tl = 615.0, Ts = 555.0;
  double Hs() const { return 0.0; }
  double Hl() const { return cp * (Tl - Ts) + L; }
  double H(double T) const
  {
    const double fl = Tl > Ts ? std::min(1.0, std::max(0.0, (T - Ts) / (Tl - Ts)))
                              : (T >= Ts ? 1.0 : 0.0);
    return cp * (T - Ts) + L * fl;
  }
  double T(double h) const
  {
    if (h <= 0.0) return Ts + h / cp;
    const double hl = Hl();
    if (h >= hl) return Tl + (h - hl) / cp;
    return Tl > Ts ? Ts + h * (Tl - Ts) / hl : Ts;    // the mush: T linear in H
  }
  double fs(double h) const
  {
    if (h <= 0.0) return 1.0;
    const double hl = Hl();
    if (h >= hl) return 0.0;
    return 1.0 - h / hl;    // linear in H across the mush, hence linear in T (or in H at Tm)
  }
};

/* Viscosity of the mush (Krieger & Dougherty 1959, Trans. Soc. Rheol. 3:137, the
   suspension law with the intrinsic viscosity 2.5 and the maximum packing fs_max):
     mu(fs) / mu_l = (1 - fs / fs_max)^(-2.5 fs_max),   capped at `cap`.
   ratio() returns that factor (>= 1). */
struct MushViscosity {
  double fs_max = 0.5, cap = 100.0;
  double ratio(double fs) const
  {
    if (fs <= 0.0) return 1.0;
    if (fs >= fs_max) return cap;
    return std::min(cap, std::pow(1.0 - fs / fs_max, -2.5 * fs_max));
  }
};

}    // namespace sphcast

#endif
