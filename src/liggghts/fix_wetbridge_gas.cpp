/* ----------------------------------------------------------------------
   fix wetbridge/gas: the gas phase of a fully periodic CFD-DEM box inside LIGGGHTS 3.8
   (wetbridge project; M. Wu, PhD thesis TU Graz 2017, chapter 6, Table 6.1).

   Syntax
     fix ID group wetbridge/gas grid NX NY NZ rho_g RHO mu_g MU couple_every N keyword value ...
       grid NX NY NZ          cells of the uniform gas grid spanning the (periodic) box
       rho_g, mu_g            gas density (kg/m3) and viscosity (Pa s)
       couple_every N         gas time step dt_g = N DEM steps
       gravity gx gy gz       m/s2 (default 0 0 0); must equal the particles' fix gravity
       pgrad balance          (default) mean pressure gradient = rho_mix g: the total momentum
                              of gas + particles stays what it is (zero: init_gas zero_momentum)
       pgrad fixed Gx Gy Gz   imposed mean pressure gradient (Pa/m)
       frozen yes|no          yes: the gas sees the particles, no force is added to them
       init_gas zero_momentum|rest   initial uniform gas velocity (default zero_momentum)
       vtk N prefix           legacy VTK of the gas field every N steps: prefix_<step>.vtk
       tol t                  pressure solve: max |continuity residual| * dt_g <= t (1e-6)
       simd yes|no            particle passes (gather, drag law, deposit, force) 4 doubles per AVX2
                              operation (default yes, used only where the CPU has AVX2), else 2 per
                              SSE2 operation; the same to round-off

   Model (docs/physics.md §10, "CFD-DEM gas phase (implementation)"):
   * Gas: volume-averaged continuity and momentum of unresolved CFD-DEM in the form where the
     gas feels -eps grad p and the particles drag + (-V_p grad p):
       d eps/dt + div(eps u) = 0   (rho_g constant)
       d(eps rho u)/dt + div(eps rho u u) = -eps grad p' - eps G + div(eps mu grad u)
                                            + eps rho g + sum_i w_i K_i (v_i - u)/V_cell
     p = p' + G.x, p' periodic, G the mean pressure gradient.
   * Grid: cell-centred, periodic; deposition and interpolation with the same trilinear
     (cloud-in-cell) weights, indices wrapped across periodic faces.
   * Each coupling (every N steps, in post_force): each rank deposits its particles'
     volume, K_i and K_i v_i (K_i from the gas field of the previous coupling), one
     MPI_Allreduce, every rank advances the same gas problem one dt_g (explicit upwind
     advection and viscous term, implicit drag, projection: variable-coefficient pressure
     Poisson equation on the faces, CG preconditioned by the exact inverse of its constant-
     coefficient part: Fourier transforms and periodic line solves), then each particle gets
     F_i = K_i (u(x_i) - v_i) - V_p (G + grad p'(x_i)), held for the next N steps. Deposit and
     force use the same weights and positions, so the gas receives exactly the opposite
     impulse: the total momentum of gas + particles changes by round-off only.
   * Drag: Beetstra et al. 2007 (cfd_kernels.h), K = 3 pi mu d (1 - phi) F(phi, Re).
   ---------------------------------------------------------------------- */
#include "fix_wetbridge_gas.h"

#include <mpi.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cstdint>
#include <ctime>
#include <algorithm>
#include <immintrin.h>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "update.h"
#include "cfd_kernels.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
/* two doubles in one SSE2 register (baseline x86-64; GCC/Clang vector extension, also portable
   to other targets): the particle passes gather and deposit two grid values per operation with
   the same per-lane arithmetic as the scalar code (bitwise the same results; no FMA contraction
   without -mfma). v2du: the same at 8-byte alignment (the deposit's 5 doubles per cell). */
using wetbridge::v2d;
typedef double v2du __attribute__((vector_size(16), aligned(8)));
/* the first 64-byte boundary at or after p (vectors allocated 8 doubles longer): cell lines of 8 doubles */
double *align64(double *p) { return (double *)(((uintptr_t)p + 63) & ~(uintptr_t)63); }
double cpu_now() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
const int RESTART_VERSION = 2;
}  // namespace

FixWetbridgeGas::FixWetbridgeGas(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), nx(0), ny(0), nz(0), nc(0), rho_g(-1.0), mu_g(-1.0), couple_every(0),
      balance(true), frozen(false), zero_momentum(true), simd(true), vtk_every(0), tol(1e-6), maxiter(2000),
      fheld(NULL), nmax(0), initialised(false), last_couple(-1), ncouple(0), nsteps(0),
      cpu_gas(0.0), cpu_cpl(0.0), cg_last(0) {
  grav[0] = grav[1] = grav[2] = 0.0;
  gfix[0] = gfix[1] = gfix[2] = 0.0;
  G[0] = G[1] = G[2] = 0.0;
  for (int i = 0; i < NVEC; ++i) vec[i] = 0.0;
  int iarg = 3;
  while (iarg < narg) {
    const char *k = arg[iarg];
    auto need = [&](int n) {
      if (iarg + n >= narg) error->all(FLERR, "fix wetbridge/gas: missing value(s) after a keyword");
    };
    auto choice = [&](const char *t, const char *f, const char *msg) {   // a two-way keyword: t -> true
      need(1);
      const char *val = arg[iarg + 1];
      iarg += 2;
      if (strcmp(val, t) == 0) return true;
      if (strcmp(val, f) != 0) error->all(FLERR, msg);
      return false;
    };
    if (strcmp(k, "grid") == 0) {
      need(3);
      nx = force->inumeric(FLERR, arg[iarg + 1]); ny = force->inumeric(FLERR, arg[iarg + 2]);
      nz = force->inumeric(FLERR, arg[iarg + 3]);
      iarg += 4;
    } else if (strcmp(k, "rho_g") == 0) {
      need(1); rho_g = force->numeric(FLERR, arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "mu_g") == 0) {
      need(1); mu_g = force->numeric(FLERR, arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "couple_every") == 0) {
      need(1); couple_every = force->inumeric(FLERR, arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "gravity") == 0) {
      need(3);
      for (int d = 0; d < 3; ++d) grav[d] = force->numeric(FLERR, arg[iarg + 1 + d]);
      iarg += 4;
    } else if (strcmp(k, "pgrad") == 0) {
      need(1);
      if (strcmp(arg[iarg + 1], "balance") == 0) { balance = true; iarg += 2; }
      else if (strcmp(arg[iarg + 1], "fixed") == 0) {
        need(4);
        balance = false;
        for (int d = 0; d < 3; ++d) gfix[d] = force->numeric(FLERR, arg[iarg + 2 + d]);
        iarg += 5;
      } else error->all(FLERR, "fix wetbridge/gas: pgrad must be 'balance' or 'fixed Gx Gy Gz'");
    } else if (strcmp(k, "frozen") == 0) {
      frozen = choice("yes", "no", "fix wetbridge/gas: frozen must be yes or no");
    } else if (strcmp(k, "init_gas") == 0) {
      zero_momentum = choice("zero_momentum", "rest", "fix wetbridge/gas: init_gas must be zero_momentum or rest");
    } else if (strcmp(k, "vtk") == 0) {
      need(2);
      vtk_every = force->inumeric(FLERR, arg[iarg + 1]);
      vtk_prefix = arg[iarg + 2];
      if (vtk_every < 0) error->all(FLERR, "fix wetbridge/gas: vtk N must be >= 0");
      iarg += 3;
    } else if (strcmp(k, "simd") == 0) {
      simd = choice("yes", "no", "fix wetbridge/gas: simd must be yes or no");
    } else if (strcmp(k, "tol") == 0) {
      need(1); tol = force->numeric(FLERR, arg[iarg + 1]); iarg += 2;
      if (!(tol > 0.0)) error->all(FLERR, "fix wetbridge/gas: tol must be > 0");
    } else {
      char msg[256];
      snprintf(msg, sizeof msg, "fix wetbridge/gas: unknown keyword '%s' (grid rho_g mu_g couple_every gravity pgrad frozen init_gas vtk tol simd)", k);
      error->all(FLERR, msg);
    }
  }
  if (nx < 1 || ny < 1 || nz < 1) error->all(FLERR, "fix wetbridge/gas: grid NX NY NZ required, each >= 1");
  if (!(rho_g > 0.0)) error->all(FLERR, "fix wetbridge/gas: rho_g required, > 0 (kg/m3)");
  if (!(mu_g > 0.0)) error->all(FLERR, "fix wetbridge/gas: mu_g required, > 0 (Pa s)");
  if (couple_every < 1) error->all(FLERR, "fix wetbridge/gas: couple_every required, integer >= 1");
  if (!atom->radius_flag || !atom->rmass_flag) error->all(FLERR, "fix wetbridge/gas: needs atom_style sphere (radius, rmass)");
  if (!domain->xperiodic || !domain->yperiodic || !domain->zperiodic)
    error->all(FLERR, "fix wetbridge/gas: the box must be periodic in x, y and z");
  if (domain->triclinic) error->all(FLERR, "fix wetbridge/gas: triclinic boxes are not supported");

  simd = simd && wetbridge::cpu_has_avx2();
  nc = nx * ny * nz;
  for (int d = 0; d < 3; ++d) lo[d] = domain->boxlo[d];
  h[0] = domain->prd[0] / nx; h[1] = domain->prd[1] / ny; h[2] = domain->prd[2] / nz;
  for (int d = 0; d < 3; ++d) ih[d] = 1.0 / h[d];   // multiplications instead of divisions in the loops
  eps.assign(nc, 1.0); p.assign(nc, 0.0); epsn.assign(nc, 1.0); acoef.assign(nc, 0.0); bcoef.assign(nc, 0.0);
  bvec.assign(nc, 0.0); zv.assign(nc, 0.0); dp.assign(nc, 0.0); pv.assign(nc, 0.0); qv.assign(nc, 0.0);
  for (int d = 0; d < 3; ++d) {
    u[d].assign(nc, 0.0); flux[d].assign(nc, 0.0); ustar[d].assign(nc, 0.0); cf[d].assign(nc, 0.0); gpd[d].assign(nc, 0.0);
  }
  for (int q = 0; q < 6; ++q) nbr[q].resize(nc);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int c = i + nx * (j + ny * k);
        nbr[0][c] = (i + 1 == nx ? 0 : i + 1) + nx * (j + ny * k);
        nbr[1][c] = (i == 0 ? nx - 1 : i - 1) + nx * (j + ny * k);
        nbr[2][c] = i + nx * ((j + 1 == ny ? 0 : j + 1) + ny * k);
        nbr[3][c] = i + nx * ((j == 0 ? ny - 1 : j - 1) + ny * k);
        nbr[4][c] = i + nx * (j + ny * (k + 1 == nz ? 0 : k + 1));
        nbr[5][c] = i + nx * (j + ny * (k == 0 ? nz - 1 : k - 1));
      }
  dep.assign(5 * (size_t)nc + 8, 0.0);
  spec_build();
  for (int d = 0; d < 3; ++d) {   // the lanes of weights_fast: x, y, z (the fourth lane idle)
    glanes.lo[d] = lo[d]; glanes.ih[d] = ih[d]; glanes.n[d] = d == 0 ? nx : d == 1 ? ny : nz;
    glanes.ni[d] = (int)glanes.n[d];
  }
  glanes.lo[3] = 0.0; glanes.ih[3] = 0.0; glanes.n[3] = 1.0; glanes.ni[3] = 1;
  glanes.str[0] = 1; glanes.str[1] = nx; glanes.str[2] = nx * ny; glanes.str[3] = 0;
  dep8.assign(5 * (size_t)nc + 8, 0.0);
  gath.assign(8 * (size_t)nc + 8, 0.0);
  d8p = align64(dep8.data());
  g8p = align64(gath.data());

  vector_flag = 1; size_vector = NVEC; global_freq = 1; extvector = 0;
  peratom_flag = 1; size_peratom_cols = 3; peratom_freq = 1;
  restart_global = 1; restart_peratom = 1; create_attribute = 1;
  grow_arrays(atom->nmax);
  atom->add_callback(0);
  atom->add_callback(1);
  for (int i = 0; i < atom->nlocal; ++i) set_arrays(i);
}

FixWetbridgeGas::~FixWetbridgeGas() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(fheld);
}

int FixWetbridgeGas::setmask() { return POST_FORCE | END_OF_STEP; }

void FixWetbridgeGas::init() {
  for (int d = 0; d < 3; ++d)
    if (std::fabs(domain->boxlo[d] - lo[d]) > 1e-12 * domain->prd[d] ||
        std::fabs(domain->prd[d] / (d == 0 ? nx : d == 1 ? ny : nz) - h[d]) > 1e-12 * h[d])
      error->all(FLERR, "fix wetbridge/gas: the box changed since the fix was defined");
}

/* ---------------- grid helpers ---------------- */

/* trilinear weights w[q] and cells of a point, corner q = a + 2 b + 4 c: cell (i_a, j_b, k_c);
   cell[q] = i + nx (j + ny k), the cell's index (the passes scale it to their layouts) */
inline void FixWetbridgeGas::weights(const double *x, int *cell, double *w) const {
  int i0, i1, j0, j1, k0, k1;
  double wx, wy, wz;
  wetbridge::cic_1d((x[0] - lo[0]) * ih[0], nx, i0, i1, wx);
  wetbridge::cic_1d((x[1] - lo[1]) * ih[1], ny, j0, j1, wy);
  wetbridge::cic_1d((x[2] - lo[2]) * ih[2], nz, k0, k1, wz);
  // corner q = a + 2 b + 4 c: cell (i_a, j_b, k_c), weight (WX[a] WY[b]) WZ[c]; the x pair of
  // weights in one SSE2 product (same operations and order per lane)
  const int r[4] = {nx * (j0 + ny * k0), nx * (j1 + ny * k0), nx * (j0 + ny * k1), nx * (j1 + ny * k1)};
  const v2d WX = {1.0 - wx, wx};
  const v2d xy0 = WX * (1.0 - wy), xy1 = WX * wy;
  const double wz0 = 1.0 - wz;
  for (int q = 0; q < 4; ++q) { cell[2 * q] = i0 + r[q]; cell[2 * q + 1] = i1 + r[q]; }
  *(v2du *)(w + 0) = xy0 * wz0; *(v2du *)(w + 2) = xy1 * wz0;
  *(v2du *)(w + 4) = xy0 * wz; *(v2du *)(w + 6) = xy1 * wz;
}

/* the deposit (4 per cell: V, K, K vx, K vy; then K vz) packed into dep (the allreduced buffer): one
   array of nc each for V, K, K vx, K vy, K vz (the totals after them are not touched); the deposit
   array is left zero for the next deposit (one pass over it instead of a separate clear) */
void FixWetbridgeGas::pack_deposit() {
  double *d4 = d8p, *d1 = d8p + 4 * (size_t)nc;
  double *d5 = dep.data();
  for (int c = 0; c < nc; ++c)
    for (int k = 0; k < 4; ++k) d5[(size_t)k * nc + c] = d4[4 * c + k];
  std::fill(d4, d4 + 4 * (size_t)nc, 0.0);
  std::copy(d1, d1 + nc, d5 + 4 * (size_t)nc);
  std::fill(d1, d1 + nc, 0.0);
}

namespace {
/* f(c, xp, xm, yp, ym, zp, zm) for every cell c in storage order with its six periodic neighbours.
   Along a row the x neighbours are c + 1, c - 1 except at its two ends, so the row's interior is
   an affine loop; f touches only its own cell's outputs (ivdep: the compiler vectorises it). f is
   always inlined (SWEEP_BODY), so it is compiled for the caller's target (AVX2 clone or default). */
#define SWEEP_BODY __attribute__((always_inline))
template <class F> inline __attribute__((always_inline)) void sweep(int nx, int ny, int nz, F f) {
  const int nxy = nx * ny;
  for (int k = 0; k < nz; ++k) {
    const int zp = (k + 1 == nz ? -k : 1) * nxy, zm = (k == 0 ? nz - 1 : -1) * nxy;
    for (int j = 0; j < ny; ++j) {
      const int yp = (j + 1 == ny ? -j : 1) * nx, ym = (j == 0 ? ny - 1 : -1) * nx;
      const int row = nx * j + nxy * k, end = row + nx - 1;
      if (nx == 1) { f(row, row, row, row + yp, row + ym, row + zp, row + zm); continue; }
      f(row, row + 1, end, row + yp, row + ym, row + zp, row + zm);
#pragma GCC ivdep
      for (int c = row + 1; c < end; ++c) f(c, c + 1, c - 1, c + yp, c + ym, c + zp, c + zm);
      f(end, row, end - 1, end + yp, end + ym, end + zp, end + zm);
    }
  }
}
}  // namespace

double *FixWetbridgeGas::field(const char *name) {
  if (strcmp(name, "eps") == 0) return eps.data();
  if (strcmp(name, "ux") == 0) return u[0].data();
  if (strcmp(name, "uy") == 0) return u[1].data();
  if (strcmp(name, "uz") == 0) return u[2].data();
  if (strcmp(name, "p") == 0) return p.data();
  return NULL;
}

/* ---------------- time stepping ---------------- */

void FixWetbridgeGas::init_gas() {
  // void fraction of the initial particles (the only extra allreduce), uniform gas velocity
  const double t0 = cpu_now();
  double **x = atom->x, **v = atom->v, *radius = atom->radius, *rmass = atom->rmass;
  const int nlocal = atom->nlocal, *mask = atom->mask;
  std::fill(dep.begin(), dep.end(), 0.0);
  std::fill(dep8.begin(), dep8.end(), 0.0);
  double *vol = d8p, *tail = dep.data() + 5 * (size_t)nc;   // the volume: first of 4 per cell
  int cell[8]; double w[8];
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    const double Vp = 4.0 / 3.0 * M_PI * radius[i] * radius[i] * radius[i];
    weights(x[i], cell, w);
    for (int q = 0; q < 8; ++q) vol[4 * (size_t)cell[q]] += w[q] * Vp;
    for (int d = 0; d < 3; ++d) tail[d] += rmass[i] * v[i][d];
  }
  pack_deposit();
  MPI_Allreduce(MPI_IN_PLACE, dep.data(), (int)dep.size(), MPI_DOUBLE, MPI_SUM, world);
  const double Vc = h[0] * h[1] * h[2];
  double gasvol = 0.0;
  for (int c = 0; c < nc; ++c) {
    eps[c] = 1.0 - dep[c] / Vc;
    if (!(eps[c] > 0.0)) error->all(FLERR, "fix wetbridge/gas: solids fraction >= 1 in a cell (grid too fine for the particles)");
    gasvol += eps[c] * Vc;
  }
  for (int d = 0; d < 3; ++d) {
    const double u0 = zero_momentum ? -tail[d] / (rho_g * gasvol) : 0.0;
    std::fill(u[d].begin(), u[d].end(), u0);
  }
  std::fill(p.begin(), p.end(), 0.0);
  for (int d = 0; d < 3; ++d)
    for (int c = 0; c < nc; ++c) flux[d][c] = 0.5 * (eps[c] + eps[nbr[2 * d][c]]) * u[d][c];
  initialised = true;
  cpu_cpl += cpu_now() - t0;
}

void FixWetbridgeGas::setup(int) {
  if (!initialised) {
    init_gas();
    couple();
    if (zero_momentum && !frozen) remove_half_step_offset();
  } else if (update->ntimestep - last_couple >= couple_every) {
    couple();
  }
  apply_held();
}

/* Velocity Verlet gives the particles only half a step of the setup forces before the first full
   step, the gas the full dt_g: the total momentum at the coupling steps (half-step particle
   velocities) would carry the constant offset -dt/2 sum_i (F_i + m_i g). Removed once from the
   uniform gas velocity (assumes gravity is the only other external force on the particles). */
void FixWetbridgeGas::remove_half_step_offset() {
  const double *rmass = atom->rmass;
  const int nlocal = atom->nlocal, *mask = atom->mask;
  double loc[3] = {0.0, 0.0, 0.0}, tot[3];
  for (int i = 0; i < nlocal; ++i)
    if (mask[i] & groupbit)
      for (int d = 0; d < 3; ++d) loc[d] += fheld[i][d] + rmass[i] * grav[d];
  MPI_Allreduce(loc, tot, 3, MPI_DOUBLE, MPI_SUM, world);
  const double Vc = h[0] * h[1] * h[2];
  double gasvol = 0.0;
  for (int c = 0; c < nc; ++c) gasvol += eps[c] * Vc;
  for (int d = 0; d < 3; ++d) {
    const double du = 0.5 * update->dt * tot[d] / (rho_g * gasvol);
    for (int c = 0; c < nc; ++c) {
      u[d][c] += du;
      flux[d][c] += 0.5 * (eps[c] + eps[nbr[2 * d][c]]) * du;
    }
  }
}

void FixWetbridgeGas::post_force(int) {
  ++nsteps;
  if (update->ntimestep - last_couple >= couple_every) couple();
  apply_held();
}

void FixWetbridgeGas::apply_held() {
  if (frozen) return;
  double **f = atom->f;
  const int nlocal = atom->nlocal, *mask = atom->mask;
  if (groupbit == 1) {   // group all
    for (int i = 0; i < nlocal; ++i) { f[i][0] += fheld[i][0]; f[i][1] += fheld[i][1]; f[i][2] += fheld[i][2]; }
    return;
  }
  for (int i = 0; i < nlocal; ++i)
    if (mask[i] & groupbit) { f[i][0] += fheld[i][0]; f[i][1] += fheld[i][1]; f[i][2] += fheld[i][2]; }
}

/* the particle passes, on vectors V of two (SSE2) or four (AVX2) doubles: the same arithmetic per
   lane in the same order whichever V (bitwise the same results); always inlined, so that the AVX2
   callers compile them with AVX2. Cell indices c from weights(): the force's gather (u, grad p')
   on 8 doubles (one cache line) per cell; the deposit's gather (eps, u) and the deposit (V, K, K vx,
   K vy; K vz apart) on 4 per cell (offset 4 c: two cells per line, so a particle's x pairs of corners
   often share one, and a smaller grid footprint; measured on Table 6.2 against 8 per cell: coupling
   CPU time 7% less for the gather; lines of a cell and its +x neighbour, twice the footprint, 8% more). */
namespace {
/* unaligned loads and stores as double accesses (a memcpy would be a char access, which may alias
   anything and makes the compiler reload the particle's data after every deposit store) */
typedef wetbridge::v4d v4du __attribute__((aligned(8)));
template <class V> struct Unal;
template <> struct Unal<v2d> { typedef v2du T; };
template <> struct Unal<wetbridge::v4d> { typedef v4du T; };
template <class V> inline __attribute__((always_inline)) V loadu(const double *p) { return *(const typename Unal<V>::T *)p; }
template <class V> inline __attribute__((always_inline)) void storeu(double *p, const V &x) { *(typename Unal<V>::T *)p = x; }
/* x in every lane */
template <class V> V bcast(double x);
template <> inline __attribute__((always_inline)) v2d bcast<v2d>(double x) { return v2d{x, x}; }
template <> inline __attribute__((always_inline)) wetbridge::v4d bcast<wetbridge::v4d>(double x) { return wetbridge::v4d{x, x, x, x}; }
/* *p in every lane: one broadcast load (GCC builds {x, x, x, x} of a loaded x from two instructions) */
inline __attribute__((always_inline)) v2d bcast_load(const v2d *, const double *p) { return bcast<v2d>(*p); }
__attribute__((target("avx2"))) inline wetbridge::v4d bcast_load(const wetbridge::v4d *, const double *p) {
  return (wetbridge::v4d)_mm256_broadcast_sd(p);
}
/* (a, b, c, d) in 4 / L vectors, built in registers (through a stack array, the AVX2 load of two
   SSE2 stores would stall store forwarding) */
inline __attribute__((always_inline)) void set4(double a, double b, double c, double d, v2d *o) { o[0] = v2d{a, b}; o[1] = v2d{c, d}; }
inline __attribute__((always_inline)) void set4(double a, double b, double c, double d, wetbridge::v4d *o) { o[0] = wetbridge::v4d{a, b, c, d}; }
/* out[0 .. N L) = sum over the 8 corners q of w[q] g[M cell[q] + (0 .. N L)] (M doubles per cell) */
template <class V, int N, int M>
inline __attribute__((always_inline)) void gather8(const double *g, const int *cell, const double *w, double *out) {
  const int L = sizeof(V) / sizeof(double);
  V t[8][N];
  for (int q = 0; q < 8; ++q) {
    const V wq = bcast_load((const V *)0, w + q);
    const double *gq = g + M * (size_t)(unsigned)cell[q];   // unsigned: no sign extension (cells >= 0)
    for (int n = 0; n < N; ++n) t[q][n] = wq * loadu<V>(gq + n * L);
  }
  // summed as a tree (three additions deep, not eight: the particle passes wait on this sum)
  for (int n = 0; n < N; ++n)
    storeu<V>(out + n * L, ((t[0][n] + t[1][n]) + (t[2][n] + t[3][n])) + ((t[4][n] + t[5][n]) + (t[6][n] + t[7][n])));
}

/* {p[0], p[1], p[2], p[2]}: three doubles without reading past them or a masked load (slow on some
   CPUs; the zero-extending forms of _mm_load_sd also stop valgrind) */
__attribute__((target("avx2"))) inline __m256d load3(const double *p) {
  return _mm256_blend_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p)), _mm256_broadcast_sd(p + 2), 0xC);
}

/* f[k] = K (g[k] - v[k]) - Vp (G[k] + g[3 + k]), k < 3 (u = g[0..2], grad p' = g[3..5]); the AVX2
   variant with the three components in the lanes of one register (the same operations per lane) */
inline __attribute__((always_inline)) void held_force(const v2d *, const double *g, const double *v, double K, double Vp,
                                                      const double *G, double *f) {
  for (int k = 0; k < 3; ++k) f[k] = K * (g[k] - v[k]) - Vp * (G[k] + g[3 + k]);
}
__attribute__((target("avx2"))) inline void held_force(const wetbridge::v4d *, const double *g, const double *v, double K,
                                                       double Vp, const double *G, double *f) {
  // three doubles in and out as a pair and a single (AVX masked stores are slow on some CPUs)
  const __m256d U = _mm256_loadu_pd(g), GP = _mm256_loadu_pd(g + 3);
  const __m256d Vv = load3(v), Gv = load3(G);
  const __m256d F = _mm256_sub_pd(_mm256_mul_pd(_mm256_set1_pd(K), _mm256_sub_pd(U, Vv)),
                                  _mm256_mul_pd(_mm256_set1_pd(Vp), _mm256_add_pd(Gv, GP)));
  _mm_storeu_pd(f, _mm256_castpd256_pd128(F));
  _mm_store_sd(f + 2, _mm256_extractf128_pd(F, 1));
}

/* the trilinear weights of FixWetbridgeGas::weights with the three directions in the lanes of one
   AVX2 register (the same operations per direction: bitwise the same weights and cells); false
   for a point more than a period outside the box (the scalar code then wraps it). The SSE2
   variant (V = v2d) is the scalar code. */
inline bool weights_fast(const v2d *, const FixWetbridgeGas::GridLanes &, const double *, int *, double *) { return false; }
__attribute__((target("avx2"))) inline bool weights_fast(const wetbridge::v4d *, const FixWetbridgeGas::GridLanes &g, const double *xi, int *cell, double *w) {
  const __m256d N = _mm256_loadu_pd(g.n), one = _mm256_set1_pd(1.0);
  const __m256d X = load3(xi);   // x, y, z, z (the idle lane: (z - 0) 0 - 1/2)
  // t = (x - lo) / h - 1/2; k = (int)(t + n) - n where t + n > 0, else floor(t) (cic_1d); w1 = t - k
  const __m256d T = _mm256_sub_pd(_mm256_mul_pd(_mm256_sub_pd(X, _mm256_loadu_pd(g.lo)), _mm256_loadu_pd(g.ih)),
                                  _mm256_set1_pd(0.5));
  const __m256d TN = _mm256_add_pd(T, N);
  const __m256d Kt = _mm256_sub_pd(_mm256_round_pd(TN, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC), N);
  const __m256d K = _mm256_blendv_pd(_mm256_floor_pd(T), Kt, _mm256_cmp_pd(TN, _mm256_setzero_pd(), _CMP_GT_OQ));
  const __m256d W1 = _mm256_sub_pd(T, K), W0 = _mm256_sub_pd(one, W1);
  const __m128i NI = _mm_loadu_si128((const __m128i *)g.ni), zero = _mm_setzero_si128();
  __m128i k = _mm256_cvtpd_epi32(K);                                   // integers: exact
  k = _mm_add_epi32(k, _mm_and_si128(NI, _mm_cmplt_epi32(k, zero)));   // wrap by one period
  k = _mm_sub_epi32(k, _mm_and_si128(NI, _mm_cmpgt_epi32(k, _mm_sub_epi32(NI, _mm_set1_epi32(1)))));
  const __m128i out = _mm_or_si128(_mm_cmplt_epi32(k, zero), _mm_cmpgt_epi32(k, _mm_sub_epi32(NI, _mm_set1_epi32(1))));
  if (!_mm_testz_si128(out, out)) return false;
  __m128i k1 = _mm_add_epi32(k, _mm_set1_epi32(1));
  k1 = _mm_andnot_si128(_mm_cmpeq_epi32(k1, NI), k1);                  // k + 1 == n: 0
  const __m128i S = _mm_loadu_si128((const __m128i *)g.str);           // 1, nx, nx ny, 0
  const __m256i P = _mm256_set_m128i(_mm_mullo_epi32(k1, S), _mm_mullo_epi32(k, S));   // i0 j0 k0 - i1 j1 k1 -
  const __m256i C = _mm256_add_epi32(_mm256_add_epi32(_mm256_permutevar8x32_epi32(P, _mm256_setr_epi32(0, 4, 0, 4, 0, 4, 0, 4)),
                                                      _mm256_permutevar8x32_epi32(P, _mm256_setr_epi32(1, 1, 5, 5, 1, 1, 5, 5))),
                                     _mm256_permutevar8x32_epi32(P, _mm256_setr_epi32(2, 2, 2, 2, 6, 6, 6, 6)));
  _mm256_storeu_si256((__m256i *)cell, C);
  // (WX[a] WY[b]) WZ[c]: {1-wx, wx, 1-wx, wx} {1-wy, 1-wy, wy, wy}, times 1-wz and wz
  const __m256d A = _mm256_permute4x64_pd(_mm256_unpacklo_pd(W0, W1), 0x44);
  const __m256d B = _mm256_permute4x64_pd(_mm256_unpackhi_pd(W0, W1), 0x50);
  const __m256d XY = _mm256_mul_pd(A, B);
  _mm256_storeu_pd(w, _mm256_mul_pd(XY, _mm256_permute4x64_pd(W0, 0xAA)));
  _mm256_storeu_pd(w + 4, _mm256_mul_pd(XY, _mm256_permute4x64_pd(W1, 0xAA)));
  return true;
}
}  // namespace

/* per block of particles: per particle the cell weights (kept for the force pass: cheaper than
   computing them again there, measured), eps and u gathered, the squared slip; per block, L
   particles per operation: Re, the drag law, K and |v| (sqrt and division correctly rounded, the
   same per lane whichever L); per particle the deposit of V_p, K, K v on its 8 cells and the
   totals in tail, in particle order */
template <class V>
inline __attribute__((always_inline)) void FixWetbridgeGas::deposit_pass(double *tail) {
  const int L = sizeof(V) / sizeof(double);
  double **x = atom->x, **v = atom->v, *radius = atom->radius, *rmass = atom->rmass;
  const int nlocal = atom->nlocal, *mask = atom->mask;
  // V, K, K vx, K vy (4 per cell) | K vz; restrict: the stores do not touch the particles' data
  double *__restrict d4 = d8p, *__restrict d1 = d8p + 4 * (size_t)nc;
  const double *gc4 = g8p;
  const int B = 128;                          // a multiple of 4 (the lanes of the block loops)
  double bphi[B], bRe[B], bF[B], bd[B], bK[B], bvm[B];
  double t0 = tail[0], t1 = tail[1], t2 = tail[2], t3 = tail[3], t4 = tail[4], t5 = tail[5], t6 = tail[6];   // in registers
  for (int i0 = 0; i0 < nlocal; i0 += B) {
    const int nb = std::min(B, nlocal - i0), nbp = (nb + 3) & ~3;
    for (int b = 0; b < nb; ++b) {
      const int i = i0 + b;
      const double *vi = v[i];
      bvm[b] = vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2];
      bd[b] = 2.0 * radius[i];
      if (!(mask[i] & groupbit)) { bphi[b] = 0.0; bRe[b] = 0.0; continue; }
      int *cell = &wcell[8 * (size_t)i];
      double *w = &wwt[8 * (size_t)i];
      if (!weights_fast((const V *)0, glanes, x[i], cell, w)) weights(x[i], cell, w);
      double g[4];                              // eps, ux, uy, uz at the particle
      gather8<V, 4 / L, 4>(gc4, cell, w, g);
      const double sx = g[1] - vi[0], sy = g[2] - vi[1], sz = g[3] - vi[2];
      bphi[b] = std::min(std::max(1.0 - g[0], 0.0), 0.95);
      bRe[b] = sx * sx + sy * sy + sz * sz;     // the squared slip until the block loop below
    }
    for (int b = nb; b < nbp; ++b) { bphi[b] = 0.0; bRe[b] = 0.0; bd[b] = 0.0; bvm[b] = 0.0; }
    // Re from the slip, |v|
    for (int b = 0; b < nbp; b += L) {
      const V slip = wetbridge::wb_sqrt(loadu<V>(bRe + b));
      storeu<V>(bRe + b, wetbridge::beetstra_Re(loadu<V>(bphi + b), slip, loadu<V>(bd + b), rho_g, mu_g));
      storeu<V>(bvm + b, wetbridge::wb_sqrt(loadu<V>(bvm + b)));
    }
    wetbridge::beetstra_F_batch(nbp, bphi, bRe, bF, L == 4);
    for (int b = 0; b < nbp; b += L)
      storeu<V>(bK + b, wetbridge::beetstra_K_of_F(loadu<V>(bphi + b), loadu<V>(bd + b), mu_g, loadu<V>(bF + b)));
    for (int b = 0; b < nb; ++b) {
      const int i = i0 + b;
      if (!(mask[i] & groupbit)) { Kp[i] = 0.0; continue; }
      const int *cell = &wcell[8 * (size_t)i];   // read from memory once per corner (memory operands)
      const double *w = &wwt[8 * (size_t)i];
      const double vx = v[i][0], vy = v[i][1], vz = v[i][2];
      const double d = bd[b], Vp = M_PI / 6.0 * d * d * d;
      const double K = bK[b];
      Kp[i] = K;
      // a cell's 4: (w (Vp, K, K, K)) (1, 1, vx, vy); the 5th (w K) vz
      V M1[4 / L], M2[4 / L];
      set4(Vp, K, K, K, M1);
      set4(1.0, 1.0, vx, vy, M2);
      for (int q = 0; q < 8; ++q) {
        const size_t cq = (unsigned)cell[q];
        double *o = d4 + 4 * cq;
        const V wq = bcast_load((const V *)0, w + q);
        for (int n = 0; n < 4 / L; ++n) storeu<V>(o + n * L, loadu<V>(o + n * L) + (wq * M1[n]) * M2[n]);
        d1[cq] += (w[q] * K) * vz;
      }
      const double m = rmass[i];
      t0 += m; t1 += Vp;
      t2 += m * vx; t3 += m * vy; t4 += m * vz;
      t5 += m * bvm[b];
      t6 += 1.0;
    }
  }
  tail[0] = t0; tail[1] = t1; tail[2] = t2; tail[3] = t3; tail[4] = t4; tail[5] = t5; tail[6] = t6;
}
__attribute__((target("avx2"))) void FixWetbridgeGas::deposit_pass_avx2(double *tail) { deposit_pass<wetbridge::v4d>(tail); }

/* per particle: u and grad p' at the particle from the new gas field (the deposit's weights), the
   force F_i = K_i (u - v_i) - V_p (G + grad p') held */
template <class V>
inline __attribute__((always_inline)) void FixWetbridgeGas::force_pass() {
  const int L = sizeof(V) / sizeof(double);
  double **v = atom->v, *radius = atom->radius;
  const int nlocal = atom->nlocal, *mask = atom->mask;
  const double *g8 = g8p;                     // ux, uy, uz, gpx, gpy, gpz per cell
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) { fheld[i][0] = fheld[i][1] = fheld[i][2] = 0.0; continue; }
    const double d = 2.0 * radius[i], Vp = M_PI / 6.0 * d * d * d;
    double g[8];                                // ux, uy, uz, gpx, gpy, gpz (, 2 unused)
    const int *cell = &wcell[8 * (size_t)i];
    const double *w = &wwt[8 * (size_t)i];
    gather8<V, (6 + L - 1) / L, 8>(g8, cell, w, g);
    held_force((const V *)0, g, v[i], Kp[i], Vp, G, fheld[i]);
  }
}
__attribute__((target("avx2"))) void FixWetbridgeGas::force_pass_avx2() { force_pass<wetbridge::v4d>(); }

void FixWetbridgeGas::couple() {
  const double t0 = cpu_now();
  const int nlocal = atom->nlocal;
  const double Vc = h[0] * h[1] * h[2];
  if ((int)Kp.size() < nlocal) { Kp.resize(nlocal); wcell.resize(8 * (size_t)nlocal); wwt.resize(8 * (size_t)nlocal); }
  // per cell interleaved (one cache line per cell visit): deposit V, K, K v; gathered eps, u. The
  // deposit array is zero here (constructor, init_gas, the last pack_deposit), dep is overwritten by
  // pack_deposit except for the totals
  double *dc = dep.data(), *tail = dc + 5 * (size_t)nc;
  std::fill(tail, dc + dep.size(), 0.0);
  double *gc4 = g8p;
  // eps, u: 4 per cell (two cells per cache line: a particle's x pairs of corners often share one)
  for (int c = 0; c < nc; ++c) { gc4[4 * c] = eps[c]; gc4[4 * c + 1] = u[0][c]; gc4[4 * c + 2] = u[1][c]; gc4[4 * c + 3] = u[2][c]; }
  if (simd) deposit_pass_avx2(tail); else deposit_pass<v2d>(tail);
  pack_deposit();
  MPI_Allreduce(MPI_IN_PLACE, dep.data(), (int)dep.size(), MPI_DOUBLE, MPI_SUM, world);
  const double t1 = cpu_now();

  // diagnostics of the state at the coupling time (gas before its step)
  double Pg[3] = {0.0, 0.0, 0.0}, Pg_abs = 0.0;
  for (int c = 0; c < nc; ++c) {
    const double m = rho_g * eps[c] * Vc;
    Pg[0] += m * u[0][c]; Pg[1] += m * u[1][c]; Pg[2] += m * u[2][c];
    Pg_abs += m * std::sqrt(u[0][c] * u[0][c] + u[1][c] * u[1][c] + u[2][c] * u[2][c]);
  }
  const double mass_p = tail[0], vol_p = tail[1];
  for (int d = 0; d < 3; ++d) {
    vec[3 + d] = mass_p > 0.0 ? tail[2 + d] / mass_p : 0.0;
    vec[10 + d] = Pg[d] + tail[2 + d];
  }
  vec[13] = Pg_abs + tail[5];

  gas_step(vol_p, mass_p);
  const double t2 = cpu_now();

  // forces on the particles from the new gas field, held for the next couple_every steps
  double *g8 = g8p;
  for (int c = 0; c < nc; ++c)
    for (int k = 0; k < 3; ++k) { g8[8 * c + k] = u[k][c]; g8[8 * c + 3 + k] = gpd[k][c]; }
  if (simd) force_pass_avx2(); else force_pass<v2d>();
  const double t3 = cpu_now();
  cpu_cpl += (t1 - t0) + (t3 - t2);
  cpu_gas += t2 - t1;
  last_couple = update->ntimestep;
  ++ncouple;

  // remaining output vector entries
  double gasvol = 0.0, ug[3] = {0.0, 0.0, 0.0};
  for (int c = 0; c < nc; ++c) {
    gasvol += eps[c] * Vc;
    for (int d = 0; d < 3; ++d) ug[d] += eps[c] * Vc * u[d][c];
  }
  for (int d = 0; d < 3; ++d) { vec[d] = ug[d] / gasvol; vec[7 + d] = G[d]; }
  const double gm = std::sqrt(grav[0] * grav[0] + grav[1] * grav[1] + grav[2] * grav[2]);
  const double Gm = std::sqrt(G[0] * G[0] + G[1] * G[1] + G[2] * G[2]);
  double dir[3] = {0.0, 0.0, 0.0};
  for (int d = 0; d < 3; ++d) dir[d] = gm > 0.0 ? -grav[d] / gm : (Gm > 0.0 ? -G[d] / Gm : 0.0);
  vec[6] = 0.0;
  for (int d = 0; d < 3; ++d) vec[6] += (vec[d] - vec[3 + d]) * dir[d];
  vec[14] = cpu_gas; vec[15] = cpu_cpl; vec[16] = (double)ncouple; vec[17] = cg_last;
  vec[18] = vol_p / (domain->prd[0] * domain->prd[1] * domain->prd[2]);
  vec[20] = (double)nsteps;
}

/* one gas step of dt_g from the deposit in dep (volume, K, K v per cell). The cell loops are sweeps
   (each cell on its own, the same arithmetic as cell by cell: vectorised by the compiler, AVX2 where
   the CPU has it); sums over the cells stay scalar loops in cell order. */
__attribute__((target_clones("avx2", "default")))
void FixWetbridgeGas::gas_step(double vol_p, double mass_p) {
  const double dt = couple_every * update->dt;
  const double Vc = h[0] * h[1] * h[2];
  // per cell (sums over the particles), one array each: V, K, K vx, K vy, K vz
  const double *dV = dep.data(), *dK = dV + nc, *dKv0 = dV + 2 * (size_t)nc, *dKv1 = dV + 3 * (size_t)nc,
               *dKv2 = dV + 4 * (size_t)nc;
  double *en = epsn.data(), *eo = eps.data(), *ac = acoef.data(), *bc = bcoef.data();
  double gasvol = 0.0;
  for (int c = 0; c < nc; ++c) {
    en[c] = 1.0 - dV[c] / Vc;
    if (!(en[c] > 0.0)) error->one(FLERR, "fix wetbridge/gas: solids fraction >= 1 in a cell (grid too fine for the particles)");
    gasvol += en[c] * Vc;
  }
  if (balance) {
    // mean pressure gradient carrying the weight of gas + particles: -G (V_gas + V_p) + g (rho_g V_gas + m_p) = 0
    const double rho_mix = (rho_g * gasvol + mass_p) / (gasvol + vol_p);
    for (int d = 0; d < 3; ++d) G[d] = rho_mix * grav[d];
  } else {
    for (int d = 0; d < 3; ++d) G[d] = gfix[d];
  }
  const double idt = 1.0 / dt, iVc = 1.0 / Vc, rho = rho_g, mu = mu_g;
  // predictor with the old pressure: a u* = rho eps u / dt - adv + visc + eps'(rho g - G - grad p') + K v / V
  for (int c = 0; c < nc; ++c) {
    ac[c] = rho * en[c] * idt + dK[c] * iVc;
    bc[c] = en[c] / ac[c];   // eps'/a: the pressure-gradient response of the cell
  }
  const double ihx = ih[0], ihy = ih[1], ihz = ih[2];
  const double ih2x = ihx * ihx, ih2y = ihy * ihy, ih2z = ihz * ihz;
  const double s0 = rho * grav[0] - G[0], s1 = rho * grav[1] - G[1], s2 = rho * grav[2] - G[2];
  const double *u0 = u[0].data(), *u1 = u[1].data(), *u2 = u[2].data();
  const double *g0 = gpd[0].data(), *g1 = gpd[1].data(), *g2 = gpd[2].data();   // grad p' of the old pressure
  double *f0 = flux[0].data(), *f1 = flux[1].data(), *f2 = flux[2].data();
  double *us0 = ustar[0].data(), *us1 = ustar[1].data(), *us2 = ustar[2].data();
  sweep(nx, ny, nz, [=](int c, int xp, int xm, int yp, int ym, int zp, int zm) SWEEP_BODY {
    // per face direction e: the upwind split of the face fluxes and the face void fractions
    const double Fx = f0[c], Fxm = f0[xm], Fy = f1[c], Fym = f1[ym], Fz = f2[c], Fzm = f2[zm];
    const double Fpp[3] = {std::max(Fx, 0.0), std::max(Fy, 0.0), std::max(Fz, 0.0)};
    const double Fpm[3] = {std::min(Fx, 0.0), std::min(Fy, 0.0), std::min(Fz, 0.0)};
    const double Fmp[3] = {std::max(Fxm, 0.0), std::max(Fym, 0.0), std::max(Fzm, 0.0)};
    const double Fmm[3] = {std::min(Fxm, 0.0), std::min(Fym, 0.0), std::min(Fzm, 0.0)};
    const double ep[3] = {0.5 * (en[c] + en[xp]), 0.5 * (en[c] + en[yp]), 0.5 * (en[c] + en[zp])};
    const double em[3] = {0.5 * (en[c] + en[xm]), 0.5 * (en[c] + en[ym]), 0.5 * (en[c] + en[zm])};
    const double ihe[3] = {ihx, ihy, ihz}, ih2e[3] = {ih2x, ih2y, ih2z};
    const int cp[3] = {xp, yp, zp}, cm[3] = {xm, ym, zm};
    const double *ud[3] = {u0, u1, u2};
    const double gc[3] = {g0[c], g1[c], g2[c]}, src[3] = {s0, s1, s2}, kv[3] = {dKv0[c], dKv1[c], dKv2[c]};
    double *usd[3] = {us0, us1, us2};
#pragma GCC unroll 3
    for (int d = 0; d < 3; ++d) {
      const double uc = ud[d][c];
      double adv = 0.0, vis = 0.0;
#pragma GCC unroll 3
      for (int e = 0; e < 3; ++e) {
        // first-order upwind without a branch: max(F, 0) u_upstream-of-+ + min(F, 0) u_other
        const double up = ud[d][cp[e]], um = ud[d][cm[e]];
        adv += rho * ((Fpp[e] * uc + Fpm[e] * up) - (Fmp[e] * um + Fmm[e] * uc)) * ihe[e];
        vis += mu * (ep[e] * (up - uc) - em[e] * (uc - um)) * ih2e[e];
      }
      // epsn (rho g - G - grad p') with rho g - G first, as the cell-by-cell code
      const double rhs = rho * eo[c] * uc * idt - adv + vis + en[c] * (src[d] - gc[d]) + kv[d] * iVc;
      usd[d][c] = rhs / ac[c];
    }
  });
  // face velocities (pressure-weighted interpolation), Poisson coefficients and right-hand side
  const double *pp = p.data();
  double *c0 = cf[0].data(), *c1 = cf[1].data(), *c2 = cf[2].data();
  const double hh0 = h[0] * h[0], hh1 = h[1] * h[1], hh2 = h[2] * h[2];
  sweep(nx, ny, nz, [=](int c, int xp, int, int yp, int, int zp, int) SWEEP_BODY {
    const int cp[3] = {xp, yp, zp};
    const double *usd[3] = {us0, us1, us2}, *gd[3] = {g0, g1, g2}, ihe[3] = {ihx, ihy, ihz}, hhe[3] = {hh0, hh1, hh2};
    double *fd[3] = {f0, f1, f2}, *cd[3] = {c0, c1, c2};
    for (int d = 0; d < 3; ++d) {
      const int q = cp[d];
      const double b0 = bc[c], bp = bc[q], bf = 0.5 * (b0 + bp);
      const double Uf = 0.5 * (usd[d][c] + b0 * gd[d][c] + usd[d][q] + bp * gd[d][q]) - bf * (pp[q] - pp[c]) * ihe[d];
      const double ef = 0.5 * (en[c] + en[q]);
      fd[d][c] = ef * Uf;           // predicted eps U on the face (corrected below)
      cd[d][c] = ef * bf / hhe[d];
    }
  });
  // b = div(eps U*) + (eps' - eps)/dt; solve A dp = -b, A = -div(eps b grad) (SPD on mean-free fields)
  double *bv = bvec.data();
  sweep(nx, ny, nz, [=](int c, int, int xm, int, int ym, int, int zm) SWEEP_BODY {
    double div = 0.0;
    div += (f0[c] - f0[xm]) * ihx; div += (f1[c] - f1[ym]) * ihy; div += (f2[c] - f2[zm]) * ihz;
    bv[c] = -(div + (en[c] - eo[c]) * idt);
  });
  double bmean = 0.0;
  for (int c = 0; c < nc; ++c) bmean += bv[c];
  bmean /= nc;
  for (int c = 0; c < nc; ++c) bv[c] -= bmean;
  cg_last = cg_solve(dt);
  // corrections
  const double *dpp = dp.data();
  double pm = 0.0;
  for (int c = 0; c < nc; ++c) pm += pp[c] + dpp[c];
  pm /= nc;
  double *uu0 = u[0].data(), *uu1 = u[1].data(), *uu2 = u[2].data();
  sweep(nx, ny, nz, [=](int c, int xp, int xm, int yp, int ym, int zp, int zm) SWEEP_BODY {
    const int cp[3] = {xp, yp, zp};
    double *fd[3] = {f0, f1, f2};
    const double ihe[3] = {ihx, ihy, ihz};
    for (int d = 0; d < 3; ++d) {
      const int q = cp[d];
      const double bf = 0.5 * (bc[c] + bc[q]);
      const double ef = 0.5 * (en[c] + en[q]);
      fd[d][c] -= ef * bf * (dpp[q] - dpp[c]) * ihe[d];
    }
    // u = u* - (eps'/a) grad dp (cell-centred gradient, grad_c)
    const double b0 = bc[c];
    uu0[c] = us0[c] - b0 * ((dpp[xp] - dpp[xm]) * (0.5 * ihx));
    uu1[c] = us1[c] - b0 * ((dpp[yp] - dpp[ym]) * (0.5 * ihy));
    uu2[c] = us2[c] - b0 * ((dpp[zp] - dpp[zm]) * (0.5 * ihz));
  });
  // continuity residual after the projection: max |div(eps U) + (eps' - eps)/dt| dt (a void fraction)
  double *rr = qv.data();
  sweep(nx, ny, nz, [=](int c, int, int xm, int, int ym, int, int zm) SWEEP_BODY {
    double div = 0.0;
    div += (f0[c] - f0[xm]) * ihx; div += (f1[c] - f1[ym]) * ihy; div += (f2[c] - f2[zm]) * ihz;
    rr[c] = std::fabs(div + (en[c] - eo[c]) * idt);
  });
  double res = 0.0;
  for (int c = 0; c < nc; ++c) res = std::max(res, rr[c]);
  vec[19] = res * dt;
  double *pw = p.data();
  for (int c = 0; c < nc; ++c) pw[c] += dpp[c] - pm;
  double *gw0 = gpd[0].data(), *gw1 = gpd[1].data(), *gw2 = gpd[2].data();
  sweep(nx, ny, nz, [=](int c, int xp, int xm, int yp, int ym, int zp, int zm) SWEEP_BODY {
    gw0[c] = (pw[xp] - pw[xm]) * (0.5 * ihx);
    gw1[c] = (pw[yp] - pw[ym]) * (0.5 * ihy);
    gw2[c] = (pw[zp] - pw[zm]) * (0.5 * ihz);
    eo[c] = en[c];
  });
}

/* y = A x, A x = sum over the faces of cell c of cf (x_c - x_nb), in the order +x, -x, +y, -y, +z, -z
   (a sweep: vectorised, AVX2 where the CPU has it); returns x . y, summed in cell order */
__attribute__((target_clones("avx2", "default")))
double FixWetbridgeGas::apply_A(const std::vector<double> &xv, std::vector<double> &yv) const {
  const double *x = xv.data(), *c0 = cf[0].data(), *c1 = cf[1].data(), *c2 = cf[2].data();
  double *y = yv.data();
  sweep(nx, ny, nz, [=](int c, int xp, int xm, int yp, int ym, int zp, int zm) SWEEP_BODY {
    const double xc = x[c];
    y[c] = c0[c] * (xc - x[xp]) + c0[xm] * (xc - x[xm]) + c1[c] * (xc - x[yp]) + c1[ym] * (xc - x[ym]) +
           c2[c] * (xc - x[zp]) + c2[zm] * (xc - x[zm]);
  });
  double dot = 0.0;
  for (int c = 0; c < nc; ++c) dot += x[c] * y[c];
  return dot;
}

/* ---------------- spectral preconditioner ----------------
   M^-1 = A0^+, A0 the constant-coefficient periodic operator with the face coefficients of each
   direction replaced by their mean cbar_d: A0 = sum_d cbar_d (2 - S_d - S_d^-1), S_d the periodic
   shift. A0 is diagonalised exactly in the two shorter directions by real orthonormal Fourier bases
   (dense transforms, so any cell count, on the line folded by its real symmetry: the cos-type modes
   from x_j + x_{n-j}, the sin modes from x_j - x_{n-j}, two blocks of about n/2 instead of one of
   n, half the operations); per pair of modes the rest is a constant-coefficient
   periodic tridiagonal system along the longest direction t, a I - c (S + S^-1) with
   a = lambda + 2 c, factored as (c / alpha)(1 - alpha S)(1 - alpha S^-1), alpha + 1/alpha = a/c,
   and solved by two first-order periodic recursions. The mode pair (0, 0) (lambda = 0: the line
   mean is the null space) uses the pseudo-inverse of 2 - S - S^-1 along t. A fixed symmetric
   positive semi-definite operator, positive on the mean-free fields CG works on. On the dilute
   bed the face coefficients stay within a few % of their mean (eps ~ 0.95), so CG needs 3-4
   iterations; on clustered fields (eps 0.4-1) 7-9. */
namespace {
/* real orthonormal Fourier basis of n points, Q[k * n + j] (mode k, point j), and the eigenvalue
   mu[k] of 2 - S - S^-1 of each mode: constant, cos/sin pairs, the alternating mode (n even) */
void fourier_basis(int n, std::vector<double> &Q, std::vector<double> &mu) {
  Q.assign((size_t)n * n, 0.0);
  mu.assign(n, 0.0);
  for (int k = 0; k < n; ++k) {
    const int f = (k + 1) / 2;   // frequency of mode k
    const bool sine = k > 0 && k % 2 == 0, last = n % 2 == 0 && k == n - 1;
    mu[k] = 2.0 - 2.0 * std::cos(2.0 * M_PI * f / n);
    for (int j = 0; j < n; ++j) {
      double q;
      if (k == 0) q = 1.0 / std::sqrt((double)n);
      else if (last) q = (j % 2 ? -1.0 : 1.0) / std::sqrt((double)n);
      else {
        const double th = 2.0 * M_PI * f * j / n;
        q = std::sqrt(2.0 / n) * (sine ? std::sin(th) : std::cos(th));
      }
      Q[(size_t)k * n + j] = q;
    }
  }
}

/* modes reordered cos-type first (the constant, cos f = 1.., the alternating mode), then sin f = 1..:
   the cos-type rows are even in j (Q[k][n - j] = Q[k][j]), the sin rows odd */
void cos_sin_order(int n, std::vector<double> &Q, std::vector<double> &mu) {
  std::vector<int> order(1, 0);
  for (int k = 1; k < n; k += 2) order.push_back(k);
  for (int k = 2; k < n; k += 2) order.push_back(k);
  std::vector<double> Q2((size_t)n * n), mu2(n);
  for (int r = 0; r < n; ++r) {
    mu2[r] = mu[order[r]];
    std::copy(&Q[(size_t)order[r] * n], &Q[(size_t)order[r] * n] + n, &Q2[(size_t)r * n]);
  }
  Q.swap(Q2); mu.swap(mu2);
}
}  // namespace

void FixWetbridgeGas::spec_build() {
  const int n[3] = {nx, ny, nz};
  // t: the longest direction (ties: the one with the larger stride, so that lines run across
  // contiguous lanes); a, b the other two
  st = 2;
  for (int d = 1; d >= 0; --d) if (n[d] > n[st]) st = d;
  sa = st == 0 ? 1 : 0;
  sb = st == 2 ? 1 : 2;
  std::vector<double> Qa, Qb;
  fourier_basis(n[sa], Qa, smua);
  fourier_basis(n[sb], Qb, smub);
  cos_sin_order(n[sa], Qa, smua);
  cos_sin_order(n[sb], Qb, smub);
  // folded line r: r_0 = x_0, r_j = x_j + x_{n-j} (j = 1..h), r_{h+1} = x_{n/2} (n even); then
  // r_{ncos + j - 1} = x_j - x_{n-j}. Blocks P[j * mb + k]: the coefficient of input j in output k
  auto blocks = [](const std::vector<double> &Q, int m, SpecDir &S) {
    const int hh = (m - 1) / 2;
    S.ncos = 1 + hh + (m % 2 == 0 ? 1 : 0);
    S.nsin = hh;
    auto jcos = [&](int r) { return r <= hh ? r : m / 2; };   // point j of folded cos entry r
    for (int inv = 0; inv < 2; ++inv)
      for (int sn = 0; sn < 2; ++sn) {
        const int mb = sn ? S.nsin : S.ncos, mo = sn ? S.ncos : 0;
        std::vector<double> &P = S.P[inv][sn];
        P.assign((size_t)mb * mb, 0.0);
        for (int j = 0; j < mb; ++j)
          for (int k = 0; k < mb; ++k) {
            // forward: mode mo + k from folded entry j; inverse: folded entry k from mode mo + j
            const int mode = mo + (inv ? j : k), r = inv ? k : j;
            const int pt = sn ? r + 1 : jcos(r);
            const size_t e = (size_t)j * mb + k;
            P[e] = Q[(size_t)mode * m + pt];
          }
      }
  };
  blocks(Qa, n[sa], sdir[0]);
  blocks(Qb, n[sb], sdir[1]);
  sfold.assign(nc, 0.0);
  std::vector<double> Qt, mut;
  fourier_basis(n[st], Qt, mut);
  const int m = n[st];
  sG.assign((size_t)m * m, 0.0);   // pseudo-inverse of 2 - S - S^-1 along t
  for (int k = 1; k < m; ++k)
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) sG[(size_t)i * m + j] += Qt[(size_t)k * m + i] * Qt[(size_t)k * m + j] / mut[k];
  salpha.assign((size_t)n[sa] * n[sb], 0.0);
  sscale.assign(salpha.size(), 0.0);
  sw.assign(nc, 0.0);
  sline.assign(std::max(nx, std::max(ny, nz)), 0.0);
  {
    const int n[3] = {nx, ny, nz}, strd[3] = {1, nx, nx * ny};
    const int L = strd[st], m = n[st];
    slane.assign(7 * (size_t)L, 0.0);
    sspecial.assign(L, 0);
    skept.assign((size_t)L * m, 0.0);
  }
}

/* per coupling: the mean face coefficients and, per mode pair, alpha, alpha / c and 1 / (1 - alpha^n_t) */
void FixWetbridgeGas::spec_setup() {
  const int n[3] = {nx, ny, nz};
  for (int d = 0; d < 3; ++d) {
    double s = 0.0;
    if (n[d] > 1) for (int c = 0; c < nc; ++c) s += cf[d][c];
    scbar[d] = s / nc;
  }
  const double ct = scbar[st];
  sden.assign(salpha.size(), 0.0);
  for (int kb = 0; kb < n[sb]; ++kb)
    for (int ka = 0; ka < n[sa]; ++ka) {
      const size_t mI = ka + (size_t)n[sa] * kb;
      const double lam = scbar[sa] * smua[ka] + scbar[sb] * smub[kb];
      if (mI == 0 || !(ct > 0.0)) {   // the null-space pair, or no coupling along t (n_t = 1)
        salpha[mI] = 0.0;
        sscale[mI] = mI == 0 ? 0.0 : 1.0 / lam;
        sden[mI] = 1.0;
        continue;
      }
      const double h2 = 0.5 * (lam + 2.0 * ct) / ct;   // (a / c) / 2 >= 1
      const double al = h2 - std::sqrt(h2 * h2 - 1.0);
      salpha[mI] = al;
      sscale[mI] = al / ct;
      sden[mI] = 1.0 / (1.0 - std::pow(al, n[st]));
    }
}

/* y = Q x along direction d (a or b; Q n_d x n_d, modes cos-type first), or Q^T x (the inverse):
   fold the line, then the cos and the sin block (forward); the blocks, then unfold (inverse). Each
   output of a block is summed over its inputs in order from 0.0, whichever path. */
__attribute__((target_clones("avx2", "default")))   // the fold loops vectorised
void FixWetbridgeGas::spec_transform(int d, bool inverse, const double *x, double *y) const {
  const int n[3] = {nx, ny, nz};
  const int m = n[d];
  if (m == 1) { if (x != y) std::copy(x, x + nc, y); return; }
  const int L = d == 0 ? 1 : d == 1 ? nx : nx * ny;   // stride of d
  const int outer = nc / (m * L), hh = (m - 1) / 2;
  const SpecDir &S = sdir[d == sa ? 0 : 1];
  const int iv = inverse ? 1 : 0;
  double *r = sfold.data();
  if (!inverse) {
    for (int o = 0; o < outer; ++o) {
      const double *xo = x + (size_t)o * m * L;
      double *ro = r + (size_t)o * m * L;
      for (int l = 0; l < L; ++l) ro[l] = xo[l];
      for (int j = 1; j <= hh; ++j) {
        const double *xa = xo + (size_t)j * L, *xb = xo + (size_t)(m - j) * L;
        double *rc = ro + (size_t)j * L, *rs = ro + (size_t)(S.ncos + j - 1) * L;
        for (int l = 0; l < L; ++l) { rc[l] = xa[l] + xb[l]; rs[l] = xa[l] - xb[l]; }
      }
      if (m % 2 == 0) {
        const double *xa = xo + (size_t)(m / 2) * L;
        double *rc = ro + (size_t)(hh + 1) * L;
        for (int l = 0; l < L; ++l) rc[l] = xa[l];
      }
    }
    spec_blocks(d, S.P[0][0].data(), S.ncos, 0, r, y);
    if (S.nsin) spec_blocks(d, S.P[0][1].data(), S.nsin, S.ncos, r, y);
    return;
  }
  spec_blocks(d, S.P[iv][0].data(), S.ncos, 0, x, r);
  if (S.nsin) spec_blocks(d, S.P[iv][1].data(), S.nsin, S.ncos, x, r);
  for (int o = 0; o < outer; ++o) {
    const double *ro = r + (size_t)o * m * L;
    double *yo = y + (size_t)o * m * L;
    for (int l = 0; l < L; ++l) yo[l] = ro[l];
    for (int j = 1; j <= hh; ++j) {
      const double *rc = ro + (size_t)j * L, *rs = ro + (size_t)(S.ncos + j - 1) * L;
      double *ya = yo + (size_t)j * L, *yb = yo + (size_t)(m - j) * L;
      for (int l = 0; l < L; ++l) { ya[l] = rc[l] + rs[l]; yb[l] = rc[l] - rs[l]; }
    }
    if (m % 2 == 0) {
      const double *rc = ro + (size_t)(hh + 1) * L;
      double *ya = yo + (size_t)(m / 2) * L;
      for (int l = 0; l < L; ++l) ya[l] = rc[l];
    }
  }
}

/* one dense block on every line along d: y[off + k] = sum_{j < mb} P[j * mb + k] x[off + j] (line
   entries at stride L), each output summed over j in order from 0.0; on vectors of two (SSE2) or
   four (AVX2, where the CPU has it) doubles, the same arithmetic per lane (bitwise the same). */
namespace {
template <class V>
inline __attribute__((always_inline)) void spec_blocks_t(int m, int L, int outer, const double *P, int mb, int off,
                                                         const double *x, double *y) {
  const int W = sizeof(V) / sizeof(double);
  if (L == 1) {
    // rows: y[k], W k per vector, 4 W (then W) k per block held in registers
    for (int o = 0; o < outer; ++o) {
      const double *xr = x + (size_t)o * m + off;
      double *yr = y + (size_t)o * m + off;
      int k = 0;
      for (; k + 4 * W <= mb; k += 4 * W) {
        V a0 = V{}, a1 = a0, a2 = a0, a3 = a0;
        for (int j = 0; j < mb; ++j) {
          const V xb = bcast<V>(xr[j]);
          const double *pj = P + (size_t)j * mb + k;
          a0 += loadu<V>(pj) * xb; a1 += loadu<V>(pj + W) * xb;
          a2 += loadu<V>(pj + 2 * W) * xb; a3 += loadu<V>(pj + 3 * W) * xb;
        }
        storeu<V>(yr + k, a0); storeu<V>(yr + k + W, a1); storeu<V>(yr + k + 2 * W, a2); storeu<V>(yr + k + 3 * W, a3);
      }
      for (; k + W <= mb; k += W) {
        V a0 = V{};
        for (int j = 0; j < mb; ++j) a0 += loadu<V>(P + (size_t)j * mb + k) * bcast<V>(xr[j]);
        storeu<V>(yr + k, a0);
      }
      for (; k < mb; ++k) {
        double s = 0.0;
        for (int j = 0; j < mb; ++j) s += P[(size_t)j * mb + k] * xr[j];
        yr[k] = s;
      }
    }
    return;
  }
  // lines across contiguous lanes: y[o][k][l] = sum_j P[j][k] x[o][j][l]; 4 k x W lanes per block
  for (int o = 0; o < outer; ++o) {
    const double *xo = x + ((size_t)o * m + off) * L;
    double *yo = y + ((size_t)o * m + off) * L;
    int k = 0;
    for (; k + 4 <= mb; k += 4) {
      int l = 0;
      for (; l + W <= L; l += W) {
        V a0 = V{}, a1 = a0, a2 = a0, a3 = a0;
        for (int j = 0; j < mb; ++j) {
          const V xv = loadu<V>(xo + (size_t)j * L + l);
          const double *pj = P + (size_t)j * mb + k;
          a0 += bcast<V>(pj[0]) * xv; a1 += bcast<V>(pj[1]) * xv;
          a2 += bcast<V>(pj[2]) * xv; a3 += bcast<V>(pj[3]) * xv;
        }
        storeu<V>(yo + (size_t)k * L + l, a0); storeu<V>(yo + (size_t)(k + 1) * L + l, a1);
        storeu<V>(yo + (size_t)(k + 2) * L + l, a2); storeu<V>(yo + (size_t)(k + 3) * L + l, a3);
      }
      for (; l < L; ++l)
        for (int kk = k; kk < k + 4; ++kk) {
          double s = 0.0;
          for (int j = 0; j < mb; ++j) s += P[(size_t)j * mb + kk] * xo[(size_t)j * L + l];
          yo[(size_t)kk * L + l] = s;
        }
    }
    for (; k < mb; ++k) {
      double *yk = yo + (size_t)k * L;
      for (int l = 0; l < L; ++l) yk[l] = 0.0;
      for (int j = 0; j < mb; ++j) {
        const double pjk = P[(size_t)j * mb + k];
        const double *xj = xo + (size_t)j * L;
        for (int l = 0; l < L; ++l) yk[l] += pjk * xj[l];
      }
    }
  }
}
__attribute__((target("avx2"))) void spec_blocks_avx2(int m, int L, int outer, const double *P, int mb, int off,
                                                      const double *x, double *y) {
  spec_blocks_t<wetbridge::v4d>(m, L, outer, P, mb, off, x, y);
}
}  // namespace

void FixWetbridgeGas::spec_blocks(int d, const double *P, int mb, int off, const double *x, double *y) const {
  const int n[3] = {nx, ny, nz};
  const int m = n[d];
  const int L = d == 0 ? 1 : d == 1 ? nx : nx * ny;
  const int outer = nc / (m * L);
  if (wetbridge::cpu_has_avx2()) spec_blocks_avx2(m, L, outer, P, mb, off, x, y);
  else spec_blocks_t<v2d>(m, L, outer, P, mb, off, x, y);
}

/* z = A0^+ r (z may not alias r) */
void FixWetbridgeGas::spec_apply(const double *r, double *z) {
  double *w = sw.data();
  // forward along a then b (r -> w -> z), the line solves in z, back along b then a (z -> w -> z)
  spec_transform(sa, false, r, w);
  spec_transform(sb, false, w, z);
  spec_lines(z);
  spec_transform(sb, true, z, w);
  spec_transform(sa, true, w, z);
}

/* the periodic line solves along t of every mode pair, in z. Lines side by side (L > 1 lanes, t
   not x) run as vectors across the lanes (the same operations per lane in the same order as one
   line at a time); the null-space pair and pairs without coupling along t one by one. */
__attribute__((target_clones("avx2", "default")))
void FixWetbridgeGas::spec_lines(double *z) {
  const int n[3] = {nx, ny, nz};
  const int m = n[st];
  const int strd[3] = {1, nx, nx * ny};
  const int L = strd[st] == 1 ? 1 : strd[st];        // lanes side by side (t = x: one lane per line)
  const int outer = nc / (m * L);
  // one line at a time (stride L)
  auto line = [&](double *ln, size_t mI) {
    const double al = salpha[mI], sc = sscale[mI], den = sden[mI];
    if (mI == 0) {   // pseudo-inverse along t of the mean line (its sum is the global sum, zero)
      double *tmp = sline.data();
      const double ct = scbar[st];
      for (int i = 0; i < m; ++i) {
        double s = 0.0;
        if (ct > 0.0) for (int j = 0; j < m; ++j) s += sG[(size_t)i * m + j] * ln[(size_t)j * L];
        tmp[i] = ct > 0.0 ? s / ct : 0.0;
      }
      for (int i = 0; i < m; ++i) ln[(size_t)i * L] = tmp[i];
      return;
    }
    if (al == 0.0) { for (int i = 0; i < m; ++i) ln[(size_t)i * L] *= sc; return; }
    // (1 - alpha S) y = b: y_0 = sum_k alpha^k b_k / (1 - alpha^m), then y_j = b_j + alpha y_{j+1}
    double s = 0.0, pw = 1.0;
    for (int k = 0; k < m; ++k) { s += pw * ln[(size_t)k * L]; pw *= al; }
    double prev = s * den;
    const double y0 = prev;
    for (int j = m - 1; j >= 1; --j) { prev = ln[(size_t)j * L] + al * prev; ln[(size_t)j * L] = prev; }
    ln[0] = y0;
    // (1 - alpha S^-1) x = y: x_0 = sum_k alpha^k y_{-k} / (1 - alpha^m), then x_j = y_j + alpha x_{j-1}
    s = ln[0]; pw = al;
    for (int k = 1; k < m; ++k) { s += pw * ln[(size_t)(m - k) * L]; pw *= al; }
    prev = s * den;
    ln[0] = prev * sc;
    for (int j = 1; j < m; ++j) { prev = ln[(size_t)j * L] + al * prev; ln[(size_t)j * L] = prev * sc; }
  };
  // mode pair of lane l in block o: (ka, kb) from the cell index of (o, 0, l)
  auto mode = [&](int o, int l) {
    const int c = (int)((size_t)o * m * L + l);
    const int idx[3] = {c % nx, (c / nx) % ny, c / (nx * ny)};
    return idx[sa] + (size_t)n[sa] * idx[sb];
  };
  double *__restrict la = slane.data(), *__restrict ls = la + L, *__restrict ld = ls + L, *__restrict s = ld + L,
         *__restrict pw = s + L, *__restrict pr = pw + L, *__restrict y0 = pr + L;
  for (int o = 0; o < outer; ++o) {
    double *__restrict blk = z + (size_t)o * m * L;
    if (L == 1) { line(blk, mode(o, 0)); continue; }
    // the special lanes' lines kept aside, the vector recursion on all lanes (a special lane with
    // alpha 0, scale 1), then the special lanes redone from their kept lines
    int nspecial = 0;
    for (int l = 0; l < L; ++l) {
      const size_t mI = mode(o, l);
      const bool special = mI == 0 || salpha[mI] == 0.0;
      la[l] = special ? 0.0 : salpha[mI]; ls[l] = special ? 1.0 : sscale[mI]; ld[l] = special ? 1.0 : sden[mI];
      if (special) {
        sspecial[nspecial] = l;
        for (int i = 0; i < m; ++i) skept[(size_t)nspecial * m + i] = blk[(size_t)i * L + l];
        ++nspecial;
      }
    }
#pragma GCC ivdep
    for (int l = 0; l < L; ++l) { s[l] = 0.0; pw[l] = 1.0; }
    for (int k = 0; k < m; ++k) {
      const double *b = blk + (size_t)k * L;
#pragma GCC ivdep
      for (int l = 0; l < L; ++l) { s[l] += pw[l] * b[l]; pw[l] *= la[l]; }
    }
#pragma GCC ivdep
    for (int l = 0; l < L; ++l) { pr[l] = s[l] * ld[l]; y0[l] = pr[l]; }
    for (int j = m - 1; j >= 1; --j) {
      double *b = blk + (size_t)j * L;
#pragma GCC ivdep
      for (int l = 0; l < L; ++l) { pr[l] = b[l] + la[l] * pr[l]; b[l] = pr[l]; }
    }
#pragma GCC ivdep
    for (int l = 0; l < L; ++l) { blk[l] = y0[l]; s[l] = blk[l]; pw[l] = la[l]; }
    for (int k = 1; k < m; ++k) {
      const double *b = blk + (size_t)(m - k) * L;
#pragma GCC ivdep
      for (int l = 0; l < L; ++l) { s[l] += pw[l] * b[l]; pw[l] *= la[l]; }
    }
#pragma GCC ivdep
    for (int l = 0; l < L; ++l) { pr[l] = s[l] * ld[l]; blk[l] = pr[l] * ls[l]; }
    for (int j = 1; j < m; ++j) {
      double *b = blk + (size_t)j * L;
#pragma GCC ivdep
      for (int l = 0; l < L; ++l) { pr[l] = b[l] + la[l] * pr[l]; b[l] = pr[l] * ls[l]; }
    }
    for (int q = 0; q < nspecial; ++q) {
      const int l = sspecial[q];
      for (int i = 0; i < m; ++i) blk[(size_t)i * L + l] = skept[(size_t)q * m + i];
      line(blk + l, mode(o, l));
    }
  }
}

/* spectrally preconditioned CG for A dp = b, started from the previous step's dp; returns the
   iterations. Table 6.2 grid (18 x 72 x 18), tol 1e-8: Jacobi-CG ~50 iterations, an aggregation
   multigrid V-cycle 12-16, this preconditioner 3-4. */
int FixWetbridgeGas::cg_solve(double dt) {
  spec_setup();
  std::vector<double> &r = bvec;   // the right-hand side becomes the residual
  apply_A(dp, qv);
  double rmax = 0.0;
  for (int c = 0; c < nc; ++c) { r[c] -= qv[c]; rmax = std::max(rmax, std::fabs(r[c])); }
  if (rmax * dt <= tol) return 0;
  spec_apply(r.data(), zv.data());
  double rz = 0.0;
  for (int c = 0; c < nc; ++c) rz += r[c] * zv[c];
  pv = zv;
  int it = 0;
  for (it = 1; it <= maxiter; ++it) {
    const double pq = apply_A(pv, qv);
    if (!(pq > 0.0)) break;
    const double alpha = rz / pq;
    rmax = 0.0;
    for (int c = 0; c < nc; ++c) {
      dp[c] += alpha * pv[c];
      const double rc = r[c] - alpha * qv[c];
      r[c] = rc;
      rmax = std::max(rmax, std::fabs(rc));
    }
    if (rmax * dt <= tol) break;
    spec_apply(r.data(), zv.data());
    double rz1 = 0.0;
    for (int c = 0; c < nc; ++c) rz1 += r[c] * zv[c];
    const double beta = rz1 / rz;
    rz = rz1;
    for (int c = 0; c < nc; ++c) pv[c] = zv[c] + beta * pv[c];
  }
  if (it > maxiter && comm->me == 0)
    error->warning(FLERR, "fix wetbridge/gas: pressure CG did not converge (maxiter)");
  return it;
}
void FixWetbridgeGas::end_of_step() {
  if (vtk_every > 0 && update->ntimestep % vtk_every == 0 && comm->me == 0) {
    char path[4096];
    snprintf(path, sizeof path, "%s_%lld.vtk", vtk_prefix.c_str(), (long long)update->ntimestep);
    write_vtk(path);
  }
}

/* legacy VTK STRUCTURED_POINTS, point data at the cell centres; written to a temporary
   file and renamed (never half-written) */
void FixWetbridgeGas::write_vtk(const char *path) {
  std::string tmp = std::string(path) + ".tmp";
  FILE *fp = fopen(tmp.c_str(), "w");
  if (!fp) { error->warning(FLERR, "fix wetbridge/gas: cannot write the vtk file"); return; }
  fprintf(fp, "# vtk DataFile Version 3.0\nwetbridge/gas step %lld\nASCII\nDATASET STRUCTURED_POINTS\n",
          (long long)update->ntimestep);
  fprintf(fp, "DIMENSIONS %d %d %d\nORIGIN %.12g %.12g %.12g\nSPACING %.12g %.12g %.12g\nPOINT_DATA %d\n", nx, ny, nz,
          lo[0] + 0.5 * h[0], lo[1] + 0.5 * h[1], lo[2] + 0.5 * h[2], h[0], h[1], h[2], nc);
  fprintf(fp, "SCALARS eps double 1\nLOOKUP_TABLE default\n");
  for (int c = 0; c < nc; ++c) fprintf(fp, "%.10g\n", eps[c]);
  fprintf(fp, "SCALARS phi double 1\nLOOKUP_TABLE default\n");
  for (int c = 0; c < nc; ++c) fprintf(fp, "%.10g\n", 1.0 - eps[c]);
  fprintf(fp, "SCALARS p double 1\nLOOKUP_TABLE default\n");
  for (int c = 0; c < nc; ++c) fprintf(fp, "%.10g\n", p[c]);
  fprintf(fp, "VECTORS U double\n");
  for (int c = 0; c < nc; ++c) fprintf(fp, "%.10g %.10g %.10g\n", u[0][c], u[1][c], u[2][c]);
  fclose(fp);
  rename(tmp.c_str(), path);
}

double FixWetbridgeGas::compute_vector(int n) { return (n >= 0 && n < NVEC) ? vec[n] : 0.0; }

/* ---------------- per-atom storage ---------------- */

void FixWetbridgeGas::grow_arrays(int nmax_new) {
  memory->grow(fheld, nmax_new, 3, "wetbridge/gas:fheld");
  for (int i = nmax; i < nmax_new; ++i) fheld[i][0] = fheld[i][1] = fheld[i][2] = 0.0;
  nmax = nmax_new;
  array_atom = fheld;
}

void FixWetbridgeGas::copy_arrays(int i, int j, int) {
  fheld[j][0] = fheld[i][0]; fheld[j][1] = fheld[i][1]; fheld[j][2] = fheld[i][2];
}

void FixWetbridgeGas::set_arrays(int i) { fheld[i][0] = fheld[i][1] = fheld[i][2] = 0.0; }

int FixWetbridgeGas::pack_exchange(int i, double *buf) {
  buf[0] = fheld[i][0]; buf[1] = fheld[i][1]; buf[2] = fheld[i][2];
  return 3;
}

int FixWetbridgeGas::unpack_exchange(int nlocal, double *buf) {
  fheld[nlocal][0] = buf[0]; fheld[nlocal][1] = buf[1]; fheld[nlocal][2] = buf[2];
  return 3;
}

int FixWetbridgeGas::pack_restart(int i, double *buf) {
  buf[0] = 4; buf[1] = fheld[i][0]; buf[2] = fheld[i][1]; buf[3] = fheld[i][2];
  return 4;
}

void FixWetbridgeGas::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int n = 0; n < nth; ++n) m += static_cast<int>(extra[nlocal][m]);
  fheld[nlocal][0] = extra[nlocal][m + 1]; fheld[nlocal][1] = extra[nlocal][m + 2]; fheld[nlocal][2] = extra[nlocal][m + 3];
}

/* global restart: header, then eps, u (3), p', face fluxes (3), grad p' (3) */
void FixWetbridgeGas::write_restart(FILE *fp) {
  if (comm->me != 0) return;
  std::vector<double> list;
  list.push_back(RESTART_VERSION); list.push_back(nx); list.push_back(ny); list.push_back(nz);
  list.push_back(initialised ? 1.0 : 0.0); list.push_back((double)last_couple); list.push_back((double)ncouple);
  list.push_back((double)nsteps); list.push_back(cpu_gas); list.push_back(cpu_cpl); list.push_back(cg_last);
  for (int d = 0; d < 3; ++d) list.push_back(G[d]);
  for (int k = 0; k < NVEC; ++k) list.push_back(vec[k]);
  list.insert(list.end(), eps.begin(), eps.end());
  for (int d = 0; d < 3; ++d) list.insert(list.end(), u[d].begin(), u[d].end());
  list.insert(list.end(), p.begin(), p.end());
  for (int d = 0; d < 3; ++d) list.insert(list.end(), flux[d].begin(), flux[d].end());
  for (int d = 0; d < 3; ++d) list.insert(list.end(), gpd[d].begin(), gpd[d].end());
  list.insert(list.end(), dp.begin(), dp.end());
  int size = (int)(list.size() * sizeof(double));
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list.data(), sizeof(double), list.size(), fp);
}

void FixWetbridgeGas::restart(char *buf) {
  const double *l = (const double *)buf;
  if ((int)l[0] != RESTART_VERSION || (int)l[1] != nx || (int)l[2] != ny || (int)l[3] != nz)
    error->all(FLERR, "fix wetbridge/gas: restart file from another grid or version");
  int m = 4;
  initialised = l[m++] != 0.0; last_couple = (bigint)l[m++]; ncouple = (bigint)l[m++];
  nsteps = (bigint)l[m++]; cpu_gas = l[m++]; cpu_cpl = l[m++]; cg_last = (int)l[m++];
  for (int d = 0; d < 3; ++d) G[d] = l[m++];
  for (int k = 0; k < NVEC; ++k) vec[k] = l[m++];
  auto take = [&](std::vector<double> &a) { std::copy(l + m, l + m + nc, a.begin()); m += nc; };
  take(eps);
  for (int d = 0; d < 3; ++d) take(u[d]);
  take(p);
  for (int d = 0; d < 3; ++d) take(flux[d]);
  for (int d = 0; d < 3; ++d) take(gpd[d]);
  take(dp);
}

double FixWetbridgeGas::memory_usage() { return (double)nmax * 3 * sizeof(double) + (double)nc * 40 * sizeof(double); }
