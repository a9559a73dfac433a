/* wetbridge: model C's bridge forces 4 pairs at a time (AVX2), for fix wet/bridge's batches.

   Compiled with -mavx2 (CMakeLists.txt); called only when the CPU has AVX2 (simd yes). The
   physics is that of wet_bridge_kernels.h: mikami_force_t and pitois_force_t instantiated with
   T = Vec4 (4 doubles in a register). The kernels header is included inside an anonymous
   namespace here, so that this file's AVX2 code of any inline function has internal linkage and
   never stands in for the scalar kernels of the other files.

   Every +, -, *, / and sqrt rounds as in the scalar kernels (no FMA: -mavx2 does not enable it);
   exp and log are glibc's vector versions (libmvec), within 4 ulp of the scalar ones. Each lane is
   computed on its own and a batch is padded to whole vectors, so a pair's force does not depend on
   its place in a batch or on the number of processes. */
#include <cmath>
#include <immintrin.h>

extern "C" __m256d _ZGVdN4v_exp(__m256d);   // glibc libmvec, x86-64 vector ABI (AVX2)
extern "C" __m256d _ZGVdN4v_log(__m256d);

namespace {

struct Mask4 { __m256d m; };

struct Vec4 {
  __m256d v;
  Vec4(double x) : v(_mm256_set1_pd(x)) {}
  explicit Vec4(__m256d x) : v(x) {}
};

inline Vec4 operator+(const Vec4 &a, const Vec4 &b) { return Vec4(_mm256_add_pd(a.v, b.v)); }
inline Vec4 operator-(const Vec4 &a, const Vec4 &b) { return Vec4(_mm256_sub_pd(a.v, b.v)); }
inline Vec4 operator*(const Vec4 &a, const Vec4 &b) { return Vec4(_mm256_mul_pd(a.v, b.v)); }
inline Vec4 operator/(const Vec4 &a, const Vec4 &b) { return Vec4(_mm256_div_pd(a.v, b.v)); }
inline Mask4 operator>(const Vec4 &a, const Vec4 &b) { return Mask4{_mm256_cmp_pd(a.v, b.v, _CMP_GT_OQ)}; }
inline Vec4 select(const Mask4 &c, const Vec4 &a, const Vec4 &b) { return Vec4(_mm256_blendv_pd(b.v, a.v, c.m)); }
template <class F> inline Vec4 select_lazy(const Mask4 &c, const F &f, const Vec4 &b) { return select(c, f(), b); }
inline Vec4 vexp(const Vec4 &x) { return Vec4(_ZGVdN4v_exp(x.v)); }
inline Vec4 vlog(const Vec4 &x) { return Vec4(_ZGVdN4v_log(x.v)); }
inline Vec4 vsqrt(const Vec4 &x) { return Vec4(_mm256_sqrt_pd(x.v)); }

#include "wet_bridge_kernels.h"

}  // namespace

/* F[b] for b < n (n a multiple of 4): -(Mikami) + Pitois, the bridge force on the line of centres
   (> 0 pushes the pair apart), as fix wet/bridge's scalar loop computes it */
void wetbridge_batch_forces_avx2(int n, const double *V, const double *D, const double *R, const double *vn,
                                 double sigma, double theta, double mu, double roughness,
                                 bool capillary, bool viscous, double *F) {
  for (int b = 0; b < n; b += 4) {
    const Vec4 v(_mm256_loadu_pd(V + b)), d(_mm256_loadu_pd(D + b)), r(_mm256_loadu_pd(R + b));
    Vec4 Fn(0.0);
    if (capillary) Fn = Fn - wetbridge::mikami_force_t<Vec4>(v, d, r, sigma, theta);
    if (viscous) Fn = Fn + wetbridge::pitois_force_t<Vec4>(v, d, r, mu, Vec4(_mm256_loadu_pd(vn + b)), Vec4(roughness * 2.0) * r);
    _mm256_storeu_pd(F + b, Fn.v);
  }
}
