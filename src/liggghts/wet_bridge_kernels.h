/* wetbridge: the physics kernels of fix wet/bridge, header-only so that the fix and the
   ctypes test entry points (wetbridge_api.cpp) evaluate exactly the same code.

   Equation numbers are those of M. Wu, PhD thesis, TU Graz 2017 (see docs/physics.md):
     shi_mccarthy            model A, (6.5) = (D.1)
     stage1_volume           model B / stage I of model C, (4.15) mono, (5.12) poly, (6.10)
     mobilities              (4.18-4.22) mono, (5.20), (5.23) poly
     filling_step            model C, exact solution of (6.11) = (4.6-4.7) over one step
                             (the exponential form behind A.11-A.20 and E.1)
     rupture_distance        Lian, (6.13)
     mikami_force            (6.14) with the ln erratum of docs/physics.md §7
     pitois_force            (6.15-6.16), D clipped at the roughness h_eps
   Pure functions of doubles: no LIGGGHTS types. */
#ifndef WETBRIDGE_KERNELS_H
#define WETBRIDGE_KERNELS_H

#include <cmath>

namespace wetbridge {

/* Closure constants, by the names of closure_keys.def (the fix's closure keyword; values from
   Python's Closure.dem_constants()). With s = S+/h0+, R_r = R1/R2 (particle 1: less liquid (mono)
   / smaller (poly)):
     V_b0+  = R_r^stage1_m (h0+)^stage1_n (stage1_c0 + stage1_c1 s + stage1_c2 s^2)
     phi_mi = mobi_coeff R_r^mobi_m (h0+)^mobi_n (1 + mobi_k s) + mobi_dh_coeff (h2+ - h1+)   */
struct Closure {
  int poly;                 // 0 mono (particle 1 = less liquid), 1 poly (particle 1 = smaller)
#define WB_CLOSURE_KEY(name) double name;
#include "closure_keys.def"
#undef WB_CLOSURE_KEY
};

/* the constants by name, in the order of closure_keys.def */
struct ClosureKey { const char *name; double Closure::*member; };
inline const ClosureKey *closure_keys(int &n) {
  static const ClosureKey keys[] = {
#define WB_CLOSURE_KEY(name) {#name, &Closure::name},
#include "closure_keys.def"
#undef WB_CLOSURE_KEY
  };
  n = (int)(sizeof keys / sizeof keys[0]);
  return keys;
}

const double PI = 3.14159265358979323846;

/* film height h (same unit as R) of a particle of radius R carrying L, inverse of (6.6), i.e. (6.7) */
inline double film_height(double L, double R) {
  if (L <= 0.0) return 0.0;
  return R * (std::cbrt(3.0 * L / (4.0 * PI * R * R * R) + 1.0) - 1.0);
}

/* liquid L on a particle of radius R with film h+ = h/R, (6.6) */
inline double film_to_liquid(double hplus, double R) {
  const double q = 1.0 + hplus;
  return 4.0 / 3.0 * PI * R * R * R * (q * q * q - 1.0);
}

/* model A (6.5): the two contributions ci (from particle i) and cj (from j) */
inline void shi_mccarthy(double Li, double Lj, double Ri, double Rj, double &ci, double &cj) {
  const double rs = Ri + Rj;
  ci = 0.5 * Li * (1.0 - std::sqrt(1.0 - Rj * Rj / (rs * rs)));
  cj = 0.5 * Lj * (1.0 - std::sqrt(1.0 - Ri * Ri / (rs * rs)));
}

/* stage-I volume V_b0+ (over R_eff^3), clipped at zero */
inline double stage1_volume(const Closure &c, double h0p, double Sp, double Rr) {
  if (h0p <= 0.0) return 0.0;
  const double s = Sp / h0p;
  const double v = std::pow(Rr, c.stage1_m) * std::pow(h0p, c.stage1_n) * (c.stage1_c0 + c.stage1_c1 * s + c.stage1_c2 * s * s);
  return v > 0.0 ? v : 0.0;
}

/* mobilities (phi_m1, phi_m2) for film heights h1+ (particle 1) and h2+, clipped at zero */
inline void mobilities(const Closure &c, double h1p, double h2p, double Sp, double Rr,
                       double &phi1, double &phi2) {
  const double h0p = 0.5 * (h1p + h2p);
  const double s = h0p > 0.0 ? Sp / h0p : 0.0;
  const double dh = h2p - h1p;   // >= 0 when particle 1 has the thinner film
  phi1 = c.mob1_coeff * std::pow(Rr, c.mob1_m) * std::pow(h0p, c.mob1_n) * (1.0 + c.mob1_k * s) + c.mob1_dh_coeff * dh;
  phi2 = c.mob2_coeff * std::pow(Rr, c.mob2_m) * std::pow(h0p, c.mob2_n) * (1.0 + c.mob2_k * s) + c.mob2_dh_coeff * dh;
  if (phi1 < 0.0) phi1 = 0.0;
  if (phi2 < 0.0) phi2 = 0.0;
}

/* exact solution of the filling ODE (6.11) over a dimensionless time dtp:
     dL1/dt+ = -a1 (phi1 L1 - V/2),  dL2/dt+ = -a2 (phi2 L2 - V/2),  dV/dt+ = -(dL1 + dL2)/dt+.
   T = L1 + L2 + V is conserved; z = (L1, L2) relaxes to the fixed point
     (L1s, L2s, Vs) = T (phi2, phi1, 2 phi1 phi2)/(phi1 + phi2 + 2 phi1 phi2)   (D.3)
   through A = [[-a1 (phi1 + 1/2), -a1/2], [-a2/2, -a2 (phi2 + 1/2)]], whose eigenvalues
   ls (slow) and lf = ls - q (fast) are real and distinct; with u = z - z*,
     exp(A t) u = e^(ls t) (u + g (A - ls I) u),   g = (1 - e^(-q t))/q.
   The same lines as wetbridge.filling.step_two_particle (ported, so that the shared test
   vectors hold both to rounding). Any dtp >= 0 (no stability limit), phi = 0 allowed. */
/* the constant part of a step: slow eigenvalue ls, e = exp(ls dtp), g (see above) */
inline void filling_coefficients(double a1, double a2, double phi1, double phi2, double dtp,
                                 double &ls, double &e, double &g) {
  const double s1 = phi1 + 0.5, s2 = phi2 + 0.5;
  const double A11 = -a1 * s1, A22 = -a2 * s2;
  const double tau = A11 + A22;
  const double det = a1 * a2 * (phi1 * phi2 + 0.5 * (phi1 + phi2));
  const double dq = a1 * s1 - a2 * s2;
  const double q = std::sqrt(dq * dq + a1 * a2);
  const double lf = 0.5 * (tau - q);
  ls = (lf != 0.0) ? det / lf : 0.0;
  g = (q * dtp < 1e-12) ? dtp * (1.0 - 0.5 * q * dtp) : -std::expm1(-q * dtp) / q;
  e = std::exp(ls * dtp);
}

/* the state-dependent part of a step, given filling_coefficients */
inline void filling_apply(double L1, double L2, double V, double a1, double a2,
                          double phi1, double phi2, double ls, double e, double g,
                          double &L1n, double &L2n, double &Vn) {
  const double A11 = -a1 * (phi1 + 0.5), A12 = -0.5 * a1, A21 = -0.5 * a2, A22 = -a2 * (phi2 + 0.5);
  const double T = L1 + L2 + V;
  const double den = phi1 + phi2 + 2.0 * phi1 * phi2;
  double L1s, L2s, Vs;
  if (den == 0.0) { L1s = 0.5 * T; L2s = 0.5 * T; Vs = 0.0 * T; }
  else { L1s = T * phi2 / den; L2s = T * phi1 / den; Vs = 2.0 * T * phi1 * phi2 / den; }
  const double u1 = L1 - L1s, u2 = L2 - L2s;
  const double w1 = (A11 - ls) * u1 + A12 * u2;
  const double w2 = A21 * u1 + (A22 - ls) * u2;
  const double v1 = e * (u1 + g * w1);
  const double v2 = e * (u2 + g * w2);
  L1n = L1s + v1;
  L2n = L2s + v2;
  Vn = Vs - (v1 + v2);
}

/* the same step written as transfers (used by the fix): particle liquids change by d1, d2
   and the bridge by -(d1 + d2); d = (e - 1) u + e g (A - ls I) u with em1 = e - 1 = expm1(ls dtp).
   At the fixed point u vanishes up to rounding, so the transfers do too (no systematic drift of
   the total liquid from re-rounding the fixed point every step). */
inline void filling_transfer(double L1, double L2, double V, double a1, double a2,
                             double phi1, double phi2, double ls, double e, double em1, double g,
                             double &d1, double &d2) {
  const double A11 = -a1 * (phi1 + 0.5), A12 = -0.5 * a1, A21 = -0.5 * a2, A22 = -a2 * (phi2 + 0.5);
  const double T = L1 + L2 + V;
  const double den = phi1 + phi2 + 2.0 * phi1 * phi2;
  double L1s, L2s;
  if (den == 0.0) { L1s = 0.5 * T; L2s = 0.5 * T; }
  else { L1s = T * phi2 / den; L2s = T * phi1 / den; }
  const double u1 = L1 - L1s, u2 = L2 - L2s;
  const double w1 = (A11 - ls) * u1 + A12 * u2;
  const double w2 = A21 * u1 + (A22 - ls) * u2;
  const double eg = e * g;
  d1 = em1 * u1 + eg * w1;
  d2 = em1 * u2 + eg * w2;
}

inline void filling_step(double L1, double L2, double V, double a1, double a2,
                         double phi1, double phi2, double dtp,
                         double &L1n, double &L2n, double &Vn) {
  double ls, e, g;
  filling_coefficients(a1, a2, phi1, phi2, dtp, ls, e, g);
  filling_apply(L1, L2, V, a1, a2, phi1, phi2, ls, e, g, L1n, L2n, Vn);
}

/* Lian et al. rupture distance (6.13): D_rup = (1 + theta/2) V^(1/3), theta in radians. The one
   copy of the rupture rule: the fix tests rupture_distance_cubed (no cbrt) with ruptured(). */
inline double rupture_factor(double theta) { return 1.0 + 0.5 * theta; }
inline double rupture_distance(double V, double theta) {
  return rupture_factor(theta) * std::cbrt(V > 0.0 ? V : 0.0);
}
/* D_rup^3 of (6.13) */
inline double rupture_distance_cubed(double V, double theta) {
  const double k = rupture_factor(theta);
  return k * k * k * V;
}
/* a bridge with D_rup^3 = D3 is gone at the surface gap D: D > 0 and D > D_rup */
inline bool ruptured(double D, double D3) { return D > 0.0 && D * D * D > D3; }

/* Mikami capillary force (6.14, ln erratum), attractive magnitude; D <= 0 counts as contact.
   Split into the V-dependent coefficients (cached per bridge by the fix) and the gap part:
     F = P exp(A D+) + Q,  P = pi R sigma exp(B),  Q = pi R sigma C. */
inline void mikami_coefficients(double V, double R, double sigma, double theta,
                                double &A, double &P, double &Q) {
  if (V <= 0.0) { A = 0.0; P = 0.0; Q = 0.0; return; }
  const double Vp = V / (R * R * R);
  const double lnV = std::log(Vp);
  A = -1.1 * std::exp(-0.53 * lnV);   // = -1.1 Vp^-0.53
  const double B = (-0.34 * lnV - 0.96) * theta * theta - 0.019 * lnV + 0.48;
  const double C = 0.0042 * lnV + 0.078;
  const double f = PI * R * sigma;
  P = f * std::exp(B);
  Q = f * C;
}

inline double mikami_gap(double A, double P, double Q, double D, double R) {
  return D > 0.0 ? P * std::exp(A * D / R) + Q : P + Q;
}

/* Model C's forces are written once, as templates over the number type T: T = double here
   (mikami_force, pitois_force), T = 4 doubles in an AVX2 register in wet_bridge_simd.cpp (the fix's
   batched forces). For T = double: select = ?:, vexp/vlog/vsqrt = std::exp/log/sqrt. Both branches
   of a select are evaluated (for vectors, lanes differ); select_lazy evaluates f only where taken
   (for T = double: once or not at all). The chosen branch is the scalar expression, term by term. */
inline double select(bool c, double a, double b) { return c ? a : b; }
template <class F> inline double select_lazy(bool c, const F &f, double b) { return c ? f() : b; }
inline double vexp(double x) { return std::exp(x); }
inline double vlog(double x) { return std::log(x); }
inline double vsqrt(double x) { return std::sqrt(x); }

/* the same force in one evaluation, F = pi R sigma (exp(A D+ + B) + C): three transcendentals
   instead of four (model C, whose V changes every step, uses this form); 0 for V <= 0 */
template <class T>
inline T mikami_force_t(const T &V, const T &D, const T &R, double sigma, double theta) {
  const auto live = V > T(0.0);
  const T Vp = select(live, V, T(1.0)) / (R * R * R);
  const T lnV = vlog(Vp);
  const T B = (T(-0.34) * lnV - T(0.96)) * T(theta) * T(theta) - T(0.019) * lnV + T(0.48);
  const T C = T(0.0042) * lnV + T(0.078);
  const T e = select_lazy(D > T(0.0), [&] { return T(-1.1) * vexp(T(-0.53) * lnV) * (D / R) + B; }, B);   // gap: D+
  return select(live, T(PI) * R * T(sigma) * (vexp(e) + C), T(0.0));
}

inline double mikami_force(double V, double D, double R, double sigma, double theta) {
  return mikami_force_t<double>(V, D, R, sigma, theta);
}

/* Pitois viscous force (6.15-6.16) for a normal approach speed vn (> 0 approaching):
   F = 3/2 pi mu R^2 X_v^2 vn / D, X_v = 1 - 1/sqrt(1 + 2 V/(pi R D^2)), D >= h_eps.
   Returned with the sign of vn: it opposes the relative normal motion; 0 for V <= 0. */
template <class T>
inline T pitois_force_t(const T &V, const T &D, const T &R, double mu, const T &vn, const T &heps) {
  const T Dc = select(D > heps, D, heps);
  const T X = T(1.0) - T(1.0) / vsqrt(T(1.0) + T(2.0) * V / (T(PI) * R * Dc * Dc));
  return select(V > T(0.0), T(1.5) * T(PI) * T(mu) * R * R * X * X * vn / Dc, T(0.0));
}

inline double pitois_force(double V, double D, double R, double mu, double vn, double heps) {
  return pitois_force_t<double>(V, D, R, mu, vn, heps);
}

}  // namespace wetbridge

#endif
