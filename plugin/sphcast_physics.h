/* -*- c++ -*- ----------------------------------------------------------
   sphcast: the fluid model's pieces, header-only, no LAMMPS includes.
   Equation numbers refer to Song et al., Foundry Technology 40(3):249 (2019), as restated
   in shared/paper/model.md.
------------------------------------------------------------------------- */

#ifndef SPHCAST_PHYSICS_H
#define SPHCAST_PHYSICS_H

#include <cmath>

namespace sphcast {

/* Tait equation of state (eq. 3, Monaghan 1994):
     P = B [ (rho/rho0)^gamma - 1 ] + pb,   B = rho0 c0^2 / gamma
   pb is an optional uniform background pressure (0 for free-surface scenes). */
struct TaitEOS {
  double rho0 = 1.0, B = 1.0, gamma = 7.0, pb = 0.0;
  double pressure(double rho) const
  {
    const double x = rho / rho0;
    if (gamma == 7.0) {    // the paper's gamma: a few multiplications instead of pow()
      const double x2 = x * x, x3 = x2 * x;
      return B * (x3 * x3 * x - 1.0) + pb;
    }
    return B * (std::pow(x, gamma) - 1.0) + pb;
  }
  // inverse EOS (used for wall particles and for initial states)
  double density(double p) const { return rho0 * std::pow((p - pb) / B + 1.0, 1.0 / gamma); }
};

/* Geometry of one pair, computed once: xij = xi - xj, r, and F = (1/r) dW/dr so that
   grad_i W_ij = xij * F. */
struct PairGeom {
  double dx[3];
  double r;
  double F;    // (1/r) dW/dr
};

/* Laminar (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214) viscous term, eq. 2 second sum:
     dv_i/dt += m_j (mu_i + mu_j)/(rho_i rho_j) v_ij (1/r_ij) dW_ij/dr
   The textbook form x_ij . grad_i W_ij / (r_ij^2 + eta^2) needs the regulariser eta because
   it divides by r^2; here F = (1/r) dW/dr is evaluated in closed form, finite at r = 0 for
   both kernels, so no regulariser (and no division) is needed. The two differ by the factor
   r^2/(r^2 + (0.01 h)^2), i.e. by less than 1e-3 for r > 0.3 h.
   Returns the scalar factor multiplying v_ij (without m_j). */
struct LaminarViscosity {
  static constexpr bool enabled = true;
  double factor(const PairGeom &g, double mui, double muj, double irhoi_irhoj) const
  {
    return (mui + muj) * irhoi_irhoj * g.F;
  }
};

/* No physical viscosity: the term vanishes from the compiled loop. */
struct NoViscosity {
  static constexpr bool enabled = false;
  double factor(const PairGeom &, double, double, double) const { return 0.0; }
};

/* Symmetric pressure term of eq. 2 (sign corrected, see model.md):
     dv_i/dt += - m_j (P_i + P_j)/(rho_i rho_j) grad_i W_ij
   Returns the scalar factor multiplying x_ij (without m_j). */
inline double pressure_factor(const PairGeom &g, double Pi, double Pj, double irhoi_irhoj)
{
  return -(Pi + Pj) * irhoi_irhoj * g.F;
}

/* Continuity, eq. 1: d rho_i/dt += m_j v_ij . grad_i W_ij. Returns the value without m_j. */
inline double continuity(const PairGeom &g, const double *vij)
{
  return (vij[0] * g.dx[0] + vij[1] * g.dx[1] + vij[2] * g.dx[2]) * g.F;
}

/* Density diffusion (delta-SPH), opt-in. Molteni & Colagrossi (2009, Comput. Phys. Commun.
   180:861): d rho_i/dt += delta h c0 sum_j V_j psi_ij . grad_i W_ij with
   psi_ij = 2 (rho_j - rho_i) x_ji / r^2, i.e. in the Laplacian form used here
     d rho_i/dt += 2 delta h c0 sum_j V_j (rho_i - rho_j) F_ij,   F = (1/r) dW/dr,
   which damps the density noise of weakly compressible SPH (c0: the largest c0 of the
   types). Not applied across fluid-wall pairs. */
struct NoDiffusion {
  static constexpr bool enabled = false;
  double coef = 0.0;
};
struct MolteniDiffusion {
  static constexpr bool enabled = true;
  double coef = 0.0;    // 2 delta h c0
  double term(double rhoi, double rhoj, double F, double Vj) const
  {
    return coef * Vj * (rhoi - rhoj) * F;
  }
};

/* Particle shifting, the per-pair part (opt-in; computed in the same pair loop).
   Fickian shifting (Lind, Xu, Stansby & Rogers 2012, J. Comput. Phys. 231:1499) with the
   anti-clumping term of Skillen et al. (2013, Comput. Methods Appl. Mech. Eng. 265:163):
     grad C_i = sum_j V_j [1 + R (W_ij / W(dx))^4] grad_i W_ij,   R = 0.2,
   and the free-surface indicator div r_i = - sum_j V_j x_ij . grad_i W_ij (= DIM in bulk). */
struct NoShift {
  static constexpr bool enabled = false;
  double weight(double) const { return 0.0; }
};
struct FickianShift {
  static constexpr bool enabled = true;
  double R = 0.2, iWdx = 1.0;    // 1 / W(particle spacing)
  double weight(double w) const
  {
    double t = w * iWdx;
    t *= t;
    return 1.0 + R * t * t;
  }
};

/* Fluid-wall pair terms (dummy-particle wall; the wall's P_b comes from fix sphcast/wall).
   Each returns the force on the fluid particle f (the wall gets the opposite) and the
   contribution to d rho_f/dt. Arguments: d = x_f - x_b, F = (1/r) dW/dr, v_fb = v_f - v_b,
   mf, mb masses, Pf, Pb pressures, irr = 1/(rho_f rho_b), n = unit normal of b into the fluid.
   The viscous pieces use the viscosity policy's factor. */
struct WallTerms {
  double f[3];
  double drho;
};

struct NoWall {
  static constexpr bool enabled = false;
};

/* The paper's wall (Song et al. 2019, eqs. 6-7): momentum only along n and only while
   repulsive (P_f + P_b > 0), a free-slip wall. Continuity (eq. 6, whose printed condition is
   garbled): with APPROACH the literal one-sided reading of model.md, m_b v_fb . grad W only
   while v_fb . n < 0; otherwise (default) the normal reading m_b (v_fb . n)(n . grad W):
   sliding along the wall changes nothing, approaching raises the density, receding lowers it.
   The one-sided form ratchets the density up near a wall at rest (docs/validation.md). */
template <bool APPROACH> struct PaperWallT {
  static constexpr bool enabled = true;
  const double *const *normal = nullptr;
  const double *const *vtilde = nullptr;
  template <class Visc>
  WallTerms terms(const Visc &, const double *d, double F, const double *vfb, double mf,
                  double mb, double Pf, double Pb, double muf, double mub, double irr, int b,
                  const double *) const
  {
    const double *n = normal[b];
    const double vn = vfb[0] * n[0] + vfb[1] * n[1] + vfb[2] * n[2];
    const double dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    WallTerms t;
    if constexpr (APPROACH)
      t.drho = vn < 0.0 ? mb * (vfb[0] * d[0] + vfb[1] * d[1] + vfb[2] * d[2]) * F : 0.0;
    else
      t.drho = mb * vn * dn * F;
    const double Ps = Pf + Pb;
    const double fm = Ps > 0.0 ? -mf * mb * Ps * irr * F * dn : 0.0;
    t.f[0] = fm * n[0];
    t.f[1] = fm * n[1];
    t.f[2] = fm * n[2];
    return t;
  }
};

/* Adami, Hu & Adams (2012, J. Comput. Phys. 231:7057) generalised wall: the full pairwise
   pressure term with P_b and the standard continuity term; with NOSLIP the viscous term
   uses the extrapolated wall velocity v~_b = 2 v_w - (Shepard average of v_fluid at b). */
template <bool NOSLIP> struct AdamiWall {
  static constexpr bool enabled = true;
  const double *const *normal = nullptr;
  const double *const *vtilde = nullptr;
  template <class Visc>
  WallTerms terms(const Visc &visc, const double *d, double F, const double *vfb, double mf,
                  double mb, double Pf, double Pb, double muf, double mub, double irr, int b,
                  const double *vf) const
  {
    WallTerms t;
    t.drho = mb * (vfb[0] * d[0] + vfb[1] * d[1] + vfb[2] * d[2]) * F;
    const double fp = -mf * mb * (Pf + Pb) * irr * F;
    t.f[0] = fp * d[0];
    t.f[1] = fp * d[1];
    t.f[2] = fp * d[2];
    if constexpr (NOSLIP && Visc::enabled) {
      PairGeom g;
      g.F = F;
      const double fv = mf * mb * visc.factor(g, muf, mub, irr);
      const double *vt = vtilde[b];
      t.f[0] += fv * (vf[0] - vt[0]);
      t.f[1] += fv * (vf[1] - vt[1]);
      t.f[2] += fv * (vf[2] - vt[2]);
    }
    return t;
  }
};

}    // namespace sphcast

#endif
