/* -*- c++ -*- ----------------------------------------------------------
   sphcast: the fluid model's pieces, header-only, no LAMMPS includes.
   Equation numbers refer to Song et al., Foundry Technology 40(3):249 (2019), as stated
   in docs/model.md (with the deviations from the paper).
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
  double rsq;    // r^2 = xij . xij
  double r;
  double F;      // (1/r) dW/dr
};

/* Viscosity policies. Each gives its force on i for one pair, multiplied by mm = m_i m_j,
   in two parts:
     f_i += fx x_ij + fv v_ij
   add() adds to fx (the pressure term's coefficient along x_ij) and sets fv. pari, parj are
   the per-particle parameters of the policy (mu for laminar, c0 for artificial); irhoi,
   irhoj are 1/rho. The fluid-wall policies below call the same add() with the wall's values.

   Laminar (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214) viscous term, eq. 2 second sum:
     dv_i/dt += m_j (mu_i + mu_j)/(rho_i rho_j) v_ij (1/r_ij) dW_ij/dr
   The textbook form x_ij . grad_i W_ij / (r_ij^2 + eta^2) needs the regulariser eta because
   it divides by r^2; here F = (1/r) dW/dr is evaluated in closed form, finite at r = 0 for
   both kernels, so no regulariser (and no division) is needed. The two differ by the factor
   r^2/(r^2 + (0.01 h)^2), i.e. by less than 1e-3 for r > 0.3 h. */
struct LaminarViscosity {
  static constexpr bool enabled = true;
  void add(const PairGeom &g, const double *, double mui, double muj, double irhoi,
           double irhoj, double mm, double &, double &fv) const
  {
    fv = mm * ((mui + muj) * (irhoi * irhoj) * g.F);
  }
};

/* Artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543, with beta = 0):
     dv_i/dt += - m_j Pi_ij grad_i W_ij,
     Pi_ij = - alpha cbar_ij h mu_ij / rhobar_ij   if v_ij . x_ij < 0 (approaching), else 0,
     mu_ij = h v_ij . x_ij / (r^2 + eta^2),  eta^2 = 0.01 h^2,
     cbar_ij = (c0_i + c0_j)/2,  rhobar_ij = (rho_i + rho_j)/2.
   Pi_ij > 0 for approaching pairs: a repulsion along x_ij. In terms of irho = 1/rho,
     Pi_ij = - alpha h^2 (c0_i + c0_j) (v_ij . x_ij) irho_i irho_j
             / ((r^2 + eta^2) (irho_i + irho_j)).
   It conserves linear and angular momentum (a central force). ci, cj: the types' c0. */
struct ArtificialViscosity {
  static constexpr bool enabled = true;
  double ah2 = 0.0;     // alpha h^2
  double eta2 = 0.0;    // 0.01 h^2
  void add(const PairGeom &g, const double *vij, double ci, double cj, double irhoi,
           double irhoj, double mm, double &fx, double &) const
  {
    const double vx = vij[0] * g.dx[0] + vij[1] * g.dx[1] + vij[2] * g.dx[2];
    const double Pi = -ah2 * (ci + cj) * vx * (irhoi * irhoj) /
        ((g.rsq + eta2) * (irhoi + irhoj));
    fx -= vx < 0.0 ? mm * Pi * g.F : 0.0;
  }
};

/* No physical viscosity: the term vanishes from the compiled loop. */
struct NoViscosity {
  static constexpr bool enabled = false;
  void add(const PairGeom &, const double *, double, double, double, double, double, double &,
           double &) const
  {
  }
};

/* Symmetric pressure term of eq. 2 (sign corrected, see docs/model.md):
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

/* Density diffusion (delta-SPH), opt-in. Each policy's term(...) is the contribution of
   neighbour j to d rho_i/dt (fluid-fluid pairs only; not applied across fluid-wall pairs).

   Molteni & Colagrossi (2009, Comput. Phys. Commun. 180:861): d rho_i/dt += delta h c0
   sum_j V_j psi_ij . grad_i W_ij with psi_ij = 2 (rho_j - rho_i) x_ji / r^2, i.e. in the
   Laplacian form used here
     d rho_i/dt += 2 delta h c0 sum_j V_j (rho_i - rho_j) F_ij,   F = (1/r) dW/dr,
   which damps the density noise of weakly compressible SPH (c0: the largest c0 of the
   types). gdot(x_ij) = g . x_ij is 0 here; gx and ti (i's type) are not used. */
struct NoDiffusion {
  static constexpr bool enabled = false;
};
struct MolteniDiffusion {
  static constexpr bool enabled = true;
  double coef = 0.0;    // 2 delta h c0
  double gdot(const double *) const { return 0.0; }
  double term(double rhoi, double rhoj, double F, double Vj, double, int) const
  {
    return coef * Vj * (rhoi - rhoj) * F;
  }
};

/* Fourtakas, Dominguez, Vacondio & Rogers (2019, Comput. Fluids 190:346): the same term on
   the dynamic part of the density, rho - rho^H, so that a fluid in hydrostatic balance is
   left alone (Molteni's term diffuses the hydrostatic density gradient near a free surface,
   where the kernel support is truncated):
     d rho_i/dt += 2 delta h c0 sum_j V_j (rho_i - rho_j + rho^H_ji) F_ij,
     rho^H_ji = rho^H_j - rho^H_i = rho0 [ (1 + rho0 g . x_ji / B)^(1/gamma) - 1 ]
   (the Tait density of the hydrostatic pressure difference P^H_j - P^H_i = rho0 g . x_ji,
   taken from P = 0 as in the paper), rho0 and B = rho0 c0^2/gamma of i's type, g the
   gravity acceleration vector. (1 + z)^(1/gamma) - 1 is evaluated by its binomial series
   to z^4: relative error below 0.2 z^4 for gamma >= 1 (0.15 z^4 for gamma = 7; 2e-5 at
   |z| = 0.1); |z| < 2 h gamma |g| / c0^2 is about 3e-3 in the shipped decks (1e-11).
   With g = 0 the term is Molteni's. gx = g . x_ij, x_ij = x_i - x_j. */
struct FourtakasDiffusion {
  static constexpr bool enabled = true;
  double coef = 0.0;                  // 2 delta h c0
  double g[3] = {0.0, 0.0, 0.0};      // gravity acceleration
  const double *rho0 = nullptr;       // per type
  const double *rho0_B = nullptr;     // per type rho0 / B
  double c1 = 0.0, c2 = 0.0, c3 = 0.0, c4 = 0.0;    // binomial coefficients of 1/gamma
  void set_gamma(double gamma)
  {
    const double a = 1.0 / gamma;
    c1 = a;
    c2 = c1 * (a - 1.0) / 2.0;
    c3 = c2 * (a - 2.0) / 3.0;
    c4 = c3 * (a - 3.0) / 4.0;
  }
  // (1 + z)^(1/gamma) - 1 for |z| << 1
  double root1m(double z) const { return z * (c1 + z * (c2 + z * (c3 + z * c4))); }
  double gdot(const double *xij) const { return g[0] * xij[0] + g[1] * xij[1] + g[2] * xij[2]; }
  double term(double rhoi, double rhoj, double F, double Vj, double gx, int ti) const
  {
    const double rhoH = rho0[ti] * root1m(-rho0_B[ti] * gx);    // rho^H_j - rho^H_i
    return coef * Vj * (rhoi - rhoj + rhoH) * F;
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

/* Corrections of the fluid-fluid pair terms (opt-in, pair_style keywords kgc and tensile).
   Two policies, each with a no-op, combined into one dispatch axis (Corrections<K, T>) so that
   the loop is compiled for {none, kgc, tensile, kgc + tensile}.

   Kernel gradient correction, first-order CSPM (Randles & Libersky 1996, Comput. Methods
   Appl. Mech. Eng. 139:375; Bonet & Lok 1999, Comput. Methods Appl. Mech. Eng. 180:97):
     M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij = - sum_j V_j F_ij x_ij (x) x_ij   (symmetric),
     L_i = M_i^-1,   grad~_i W_ij = L_i grad_i W_ij,
   so that sum_j V_j (f_j - f_i) grad~_i W_ij = grad f exactly for a linear f on any particle
   set (V_j = m_j / rho_j). Where the support is truncated (free surface, few neighbours) M_i
   is ill-conditioned: with lmin its smallest eigenvalue (1 in the bulk, 1/2 at a flat free
   surface, 1/4 in a corner) the pair uses L_i = I + s (M_i^-1 - I),
   s = clamp((lmin - KGC_LMIN0) / (KGC_LMIN1 - KGC_LMIN0), 0, 1): the identity in the
   free-surface row (lmin 0.29-0.61 on a lattice displaced by up to 0.2 dx, h = 1.3 dx, 2D),
   the full correction in the bulk (lmin 0.81-1.0 there; 0.78-1.0 at 0.25 dx, 0.74 at 0.3 dx),
   a linear blend between (no jump in the force when a particle crosses the threshold).
   Applied to the fluid-fluid pairs:
     continuity   d rho_i/dt += m_j v_ij . L_i grad_i W_ij  (exact div v for a linear v field
                                                              at uniform density),
     pressure     dv_i/dt   += - m_j (P_i + P_j)/(rho_i rho_j) (L_i + L_j)/2 grad_i W_ij,
   the symmetrised form, antisymmetric in i and j: linear momentum is conserved exactly
   (angular momentum only to the order of L - I: the pair force is no longer along x_ij).
   Viscosity, diffusion, shifting and the fluid-wall terms use the uncorrected gradient.
   L is stored as its six components xx yy zz xy xz yz (2D: zz = 1, xz = yz = 0). */
constexpr double KGC_LMIN0 = 0.55;
constexpr double KGC_LMIN1 = 0.75;
struct alignas(64) KgcMatrix {
  double a[6];    // xx yy zz xy xz yz
};
struct NoKgc {
  static constexpr bool enabled = false;
};
struct Kgc {
  static constexpr bool enabled = true;
  const KgcMatrix *L = nullptr;    // owned + ghost
  // out = L d
  static void apply(const double *L, const double *d, double *out)
  {
    out[0] = L[0] * d[0] + L[3] * d[1] + L[4] * d[2];
    out[1] = L[3] * d[0] + L[1] * d[1] + L[5] * d[2];
    out[2] = L[4] * d[0] + L[5] * d[1] + L[2] * d[2];
  }
};

/* Tensile-instability correction (Monaghan 2000, J. Comput. Phys. 159:290; Gray, Monaghan &
   Swift 2001, Comput. Methods Appl. Mech. Eng. 190:6641): an artificial pressure added to
   the pressure term of pairs in tension,
     dv_i/dt += - m_j R_ij f_ij^n grad_i W_ij,   f_ij = W(r_ij) / W(dx),
     R_ij = eps (P-_i + P-_j) / (rho_i rho_j),   P- = max(-P, 0),
   Monaghan's R_a = eps |P_a| / rho_a^2 for P_a < 0 written for this pressure term's
   (P_i + P_j)/(rho_i rho_j) form; pairs of positive pressure are left alone (R = 0). The
   short-range repulsion f^n (largest for r < dx) keeps stretched particles from pairing up.
   eps = 0.2, n = 4 by default (Monaghan 2000); dx the mean particle spacing (m/rho0)^(1/d).
   Fluid-fluid pairs only (a wall never pulls, see the pair loop). */
struct NoTensile {
  static constexpr bool enabled = false;
};
struct MonaghanTensile {
  static constexpr bool enabled = true;
  double eps = 0.2, iWdx = 1.0;    // 1 / W(dx)
  int n = 4;
  static double neg(double P) { return P < 0.0 ? -P : 0.0; }
  // the artificial pressure eps (P-_i + P-_j) f^n to add to P_i + P_j; w = W(r)
  double pressure(double negsum, double w) const
  {
    const double f = w * iWdx;
    double fn;
    if (n == 4) {
      const double f2 = f * f;
      fn = f2 * f2;
    } else {
      fn = 1.0;
      double b = f;
      for (int e = n; e > 0; e >>= 1) {
        if (e & 1) fn *= b;
        b *= b;
      }
    }
    return eps * negsum * fn;
  }
};

template <class K, class T> struct Corrections {
  using KgcPolicy = K;
  using TensilePolicy = T;
};

/* Fluid-wall pair terms (dummy-particle wall; the wall's P_b comes from fix sphcast/wall).
   Each returns the force on the fluid particle f (the wall gets the opposite) and the
   contribution to d rho_f/dt. Arguments: g the pair's geometry with g.dx = x_f - x_b,
   v_fb = v_f - v_b, mf, mb masses, Pf, Pb pressures, parf, parb the viscosity policy's
   per-particle parameters, irhof, irhob = 1/rho, b the wall particle's index (its unit normal
   into the fluid n and extrapolated velocity v~), vf the fluid particle's velocity.
   The wall models' variants (approach, noslip) are runtime flags, not template parameters:
   the wall branch of the pair loop runs scalar anyway, and the flag is the same for every
   pair, so it costs one predicted branch and keeps the number of compiled loops down. */
struct WallTerms {
  double f[3];
  double drho;
};

struct NoWall {
  static constexpr bool enabled = false;
};

/* The paper's wall (Song et al. 2019, eqs. 6-7): momentum only along n and only while
   repulsive (P_f + P_b > 0), a free-slip wall with no viscous term (of either viscosity
   policy). Continuity (eq. 6, whose printed condition is garbled): with approach the literal
   one-sided reading of the paper's wall, m_b v_fb . grad W only while v_fb . n < 0; otherwise
   (default) the normal reading m_b (v_fb . n)(n . grad W): sliding along the wall changes
   nothing, approaching raises the density, receding lowers it. The one-sided form ratchets
   the density up near a wall at rest (docs/fix_sphcast_wall.md; tests/test_wall.py). */
struct PaperWall {
  static constexpr bool enabled = true;
  const double *const *normal = nullptr;
  const double *const *vtilde = nullptr;
  bool approach = false;
  template <class Visc>
  WallTerms terms(const Visc &, const PairGeom &g, const double *vfb, double mf, double mb,
                  double Pf, double Pb, double, double, double irhof, double irhob, int b,
                  const double *) const
  {
    const double *n = normal[b];
    const double *d = g.dx;
    const double F = g.F;
    const double vn = vfb[0] * n[0] + vfb[1] * n[1] + vfb[2] * n[2];
    const double dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    WallTerms t;
    if (approach)
      t.drho = vn < 0.0 ? mb * (vfb[0] * d[0] + vfb[1] * d[1] + vfb[2] * d[2]) * F : 0.0;
    else
      t.drho = mb * vn * dn * F;
    const double Ps = Pf + Pb;
    const double fm = Ps > 0.0 ? -mf * mb * Ps * (irhof * irhob) * F * dn : 0.0;
    t.f[0] = fm * n[0];
    t.f[1] = fm * n[1];
    t.f[2] = fm * n[2];
    return t;
  }
};

/* Adami, Hu & Adams (2012, J. Comput. Phys. 231:7057) generalised wall: the full pairwise
   pressure term with P_b and the standard continuity term; with noslip the viscosity
   policy's term (laminar or artificial) with the extrapolated wall velocity
   v~_b = 2 v_w - (Shepard average of v_fluid at b) in place of v_b; free slip: no viscous
   term. */
struct AdamiWall {
  static constexpr bool enabled = true;
  const double *const *normal = nullptr;
  const double *const *vtilde = nullptr;
  bool noslip = false;
  template <class Visc>
  WallTerms terms(const Visc &visc, const PairGeom &g, const double *vfb, double mf,
                  double mb, double Pf, double Pb, double parf, double parb, double irhof,
                  double irhob, int b, const double *vf) const
  {
    const double *d = g.dx;
    WallTerms t;
    t.drho = mb * (vfb[0] * d[0] + vfb[1] * d[1] + vfb[2] * d[2]) * g.F;
    const double mm = mf * mb;
    double fx = -mm * (Pf + Pb) * (irhof * irhob) * g.F, fv = 0.0;
    if constexpr (Visc::enabled) {
      if (noslip) {
        const double *vt = vtilde[b];
        const double vrel[3] = {vf[0] - vt[0], vf[1] - vt[1], vf[2] - vt[2]};
        visc.add(g, vrel, parf, parb, irhof, irhob, mm, fx, fv);
        t.f[0] = fx * d[0] + fv * vrel[0];
        t.f[1] = fx * d[1] + fv * vrel[1];
        t.f[2] = fx * d[2] + fv * vrel[2];
        return t;
      }
    }
    t.f[0] = fx * d[0];
    t.f[1] = fx * d[1];
    t.f[2] = fx * d[2];
    return t;
  }
};

}    // namespace sphcast

#endif
