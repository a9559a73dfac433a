/* Pure kernels of the CFD-DEM gas phase (fix wetbridge/gas): the Beetstra drag law and the
   trilinear (cloud-in-cell) weights on a periodic cell-centred grid. The Python reference of
   the drag law is wetbridge.cfddem.drag; both are held equal by tests/vectors/drag.json. */
#ifndef WETBRIDGE_CFD_KERNELS_H
#define WETBRIDGE_CFD_KERNELS_H

#include <cmath>

namespace wetbridge {

/* Beetstra, van der Hoef & Kuipers (AIChE J. 53 (2007) 489), thesis Table 6.1:
   F = f_drag / (3 pi mu_g d_p U), U = (1 - phi)|u - v| the superficial slip, the drag
   WITHOUT the pressure-gradient (buoyancy) part; Re = (1 - phi) rho_g d_p |u - v| / mu_g.
   The inertial term is written with Re^b, b = (1 + 4 phi)/2, multiplied into numerator and
   denominator, so that Re = 0 gives its limit 0 (no 0 * inf). */
inline double beetstra_F(double phi, double Re) {
  const double e = 1.0 - phi;
  const double F0 = 10.0 * phi / (e * e) + e * e * (1.0 + 1.5 * std::sqrt(phi));
  if (!(Re > 0.0)) return F0;
  // powers through one log and three exp (cheaper than three pow; within a few ulp of them)
  const double b = 0.5 * (1.0 + 4.0 * phi), lnRe = std::log(Re);
  const double Reb = std::exp(b * lnRe);
  const double num = (1.0 / e + 3.0 * phi * e) * Re + 8.4 * std::exp(0.657 * lnRe);
  const double F1 = 0.413 / (24.0 * e * e) * num * Reb / (Reb + std::exp(3.0 * phi * 2.302585092994045684));
  return F0 + F1;
}

/* drag coefficient K of one particle: f_drag = K (u - v), K = 3 pi mu d (1 - phi) F(phi, Re) */
inline double beetstra_K(double phi, double slip, double d, double rho_g, double mu_g) {
  const double Re = (1.0 - phi) * rho_g * d * slip / mu_g;
  return 3.0 * M_PI * mu_g * d * (1.0 - phi) * beetstra_F(phi, Re);
}

/* trilinear weights of a point on a periodic cell-centred grid (one direction): the two
   cells i0, i1 (wrapped into [0, n)) and the weight w1 of i1 (w0 = 1 - w1). s = (x - lo)/h. */
inline void cic_1d(double s, int n, int &i0, int &i1, double &w1) {
  const double t = s - 0.5;
  // floor(t) without a libm call (baseline x86-64 has no SSE4.1 round): truncation of the
  // positive t + n for points less than a period below the box (atoms are at most a skin outside)
  int k = t + n > 0.0 ? (int)(t + n) - n : (int)std::floor(t);
  w1 = t - k;
  if (k < 0) k += n;                     // wrap by one period without an integer division,
  else if (k >= n) k -= n;               // and by the division only for a point further out
  if (k < 0 || k >= n) { k %= n; if (k < 0) k += n; }
  i0 = k;
  i1 = k + 1 == n ? 0 : k + 1;
}

}  // namespace wetbridge

#endif
