/* Pure kernels of the CFD-DEM gas phase (fix wetbridge/gas): the Beetstra drag law (scalar, two
   points per SSE2 operation, four per AVX2 operation where the CPU has AVX2) and the trilinear (cloud-in-cell) weights on a periodic
   cell-centred grid. The Python reference of the drag law is wetbridge.cfddem.drag; both are held
   equal by tests/vectors/drag.json. */
#ifndef WETBRIDGE_CFD_KERNELS_H
#define WETBRIDGE_CFD_KERNELS_H

#include <cmath>
#include <cstring>
#include <emmintrin.h>

// glibc libmvec (x86-64 vector ABI, SSE2 variants: any x86-64 CPU; linked as -lmvec)
extern "C" __m128d _ZGVbN2v_exp(__m128d);
extern "C" __m128d _ZGVbN2v_log(__m128d);

namespace wetbridge {

/* two doubles in one SSE2 register (baseline x86-64; GCC/Clang vector extension): +, -, *, / act
   per lane, rounding as the scalar operations (no FMA contraction without -mfma) */
typedef double v2d __attribute__((vector_size(16)));
/* four doubles in one AVX register: only inside functions compiled for AVX2 (target attribute),
   called where the CPU has it (cpu_has_avx2) */
typedef double v4d __attribute__((vector_size(32)));

inline double wb_sqrt(double x) { return std::sqrt(x); }
inline double wb_log(double x) { return std::log(x); }
inline double wb_exp(double x) { return std::exp(x); }
inline v2d wb_sqrt(v2d x) { return _mm_sqrt_pd(x); }
inline v2d wb_log(v2d x) { return _ZGVbN2v_log(x); }
inline v2d wb_exp(v2d x) { return _ZGVbN2v_exp(x); }
}  // namespace wetbridge
// glibc libmvec, AVX2 variants (4 lanes)
extern "C" wetbridge::v4d _ZGVdN4v_exp(wetbridge::v4d);
extern "C" wetbridge::v4d _ZGVdN4v_log(wetbridge::v4d);
namespace wetbridge {
__attribute__((target("avx2"))) inline v4d wb_sqrt(v4d x) { return __builtin_ia32_sqrtpd256(x); }
__attribute__((target("avx2"))) inline v4d wb_log(v4d x) { return _ZGVdN4v_log(x); }
__attribute__((target("avx2"))) inline v4d wb_exp(v4d x) { return _ZGVdN4v_exp(x); }
inline bool cpu_has_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}

/* Beetstra, van der Hoef & Kuipers (AIChE J. 53 (2007) 489), thesis Table 6.1:
   F = f_drag / (3 pi mu_g d_p U), U = (1 - phi)|u - v| the superficial slip, the drag
   WITHOUT the pressure-gradient (buoyancy) part; Re = (1 - phi) rho_g d_p |u - v| / mu_g.
     F = 10 phi/e^2 + e^2 (1 + 1.5 sqrt(phi))
         + 0.413 Re / (24 e^2) (1/e + 3 phi e + 8.4 Re^-0.343) / (1 + 10^(3 phi) Re^-b),
   e = 1 - phi, b = (1 + 4 phi)/2, written with one log and two exp:
     Re^0.657 = exp(0.657 ln Re), 10^(3 phi) Re^-b = exp(3 phi ln 10 - b ln Re).
   Re = 0 gives its limit F0 without a branch (ln 0 = -inf: exp(-inf) = 0 in the numerator,
   1 / (1 + exp(+inf)) = 0), so the same code runs per lane on vectors (T = v2d, v4d; always
   inlined, so that T = v4d is compiled inside its AVX2 caller). */
// T = v4d: always inlined into AVX2 code, never called across the ABI that -Wpsabi notes (GCC
// emits the note at the end of the translation unit, so it stays off in the files including this)
#pragma GCC diagnostic ignored "-Wpsabi"
template <class T>
inline __attribute__((always_inline)) T beetstra_F_t(const T &phi, const T &Re) {
  const T e = 1.0 - phi, e2 = e * e;
  const T F0 = 10.0 * phi / e2 + e2 * (1.0 + 1.5 * wb_sqrt(phi));
  const T lnRe = wb_log(Re);
  const T num = (1.0 / e + 3.0 * phi * e) * Re + 8.4 * wb_exp(0.657 * lnRe);
  const T den = 1.0 + wb_exp(3.0 * 2.302585092994045684 * phi - 0.5 * (1.0 + 4.0 * phi) * lnRe);
  return F0 + 0.413 / (24.0 * e2) * num / den;
}

/* scalar: glibc's log and exp */
inline double beetstra_F(double phi, double Re) { return beetstra_F_t<double>(phi, Re); }

/* F[i] for i < n, four points per AVX2 operation (glibc's AVX2 vector log and exp); each lane on its
   own, the last n % 4 points in padded lanes */
__attribute__((target("avx2"))) inline void beetstra_F_batch_avx2(int n, const double *phi, const double *Re, double *F) {
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    v4d p, r;                               // unaligned loads and store (memcpy)
    std::memcpy(&p, phi + i, sizeof p); std::memcpy(&r, Re + i, sizeof r);
    const v4d f = beetstra_F_t<v4d>(p, r);
    std::memcpy(F + i, &f, sizeof f);
  }
  if (i < n) {
    v4d p = {0.0, 0.0, 0.0, 0.0}, r = p;
    for (int k = 0; i + k < n; ++k) { p[k] = phi[i + k]; r[k] = Re[i + k]; }
    const v4d f = beetstra_F_t<v4d>(p, r);
    for (int k = 0; i + k < n; ++k) F[i + k] = f[k];
  }
}

/* F[i] for i < n: avx2 (default: where the CPU has AVX2) four points per operation, else two per
   SSE2 operation (glibc's vector log and exp, libmvec: within 4 ulp of the scalar ones); either way
   each lane on its own (a point's F does not depend on its neighbours in the batch), the last
   points padded */
inline void beetstra_F_batch(int n, const double *phi, const double *Re, double *F, bool avx2 = cpu_has_avx2()) {
  if (avx2 && cpu_has_avx2()) { beetstra_F_batch_avx2(n, phi, Re, F); return; }
  int i = 0;
  for (; i + 2 <= n; i += 2) {
    v2d p, r;
    std::memcpy(&p, phi + i, sizeof p); std::memcpy(&r, Re + i, sizeof r);
    const v2d f = beetstra_F_t<v2d>(p, r);
    std::memcpy(F + i, &f, sizeof f);
  }
  if (i < n) {
    const v2d p = {phi[i], 0.0}, r = {Re[i], 0.0};
    F[i] = beetstra_F_t<v2d>(p, r)[0];
  }
}

/* particle Reynolds number and drag coefficient K of a particle, f_drag = K (u - v),
   K = 3 pi mu d (1 - phi) F(phi, Re); T = double or a vector of particles (v2d, v4d: the same
   operations per lane, always inlined like beetstra_F_t) */
template <class T>
inline __attribute__((always_inline)) T beetstra_Re(const T &phi, const T &slip, const T &d, double rho_g, double mu_g) {
  return (1.0 - phi) * rho_g * d * slip / mu_g;
}
template <class T>
inline __attribute__((always_inline)) T beetstra_K_of_F(const T &phi, const T &d, double mu_g, const T &F) {
  return 3.0 * M_PI * mu_g * d * (1.0 - phi) * F;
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
