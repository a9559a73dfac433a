/* fix wetbridge/gas: the gas phase of a fully periodic CFD-DEM box (M. Wu, PhD thesis TU Graz
   2017, chapter 6, Table 6.1) inside LIGGGHTS 3.8 (see fix_wetbridge_gas.cpp for the syntax). */
#ifndef WETBRIDGE_FIX_WETBRIDGE_GAS_H
#define WETBRIDGE_FIX_WETBRIDGE_GAS_H

#include "fix.h"
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixWetbridgeGas : public Fix {
 public:
  FixWetbridgeGas(class LAMMPS *, int, char **);
  ~FixWetbridgeGas();
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  void end_of_step();

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int) { return 4; }
  int maxsize_restart() { return 4; }
  void write_restart(FILE *);
  void restart(char *);

  double compute_vector(int);
  double memory_usage();

  // for the C API: grid and the replicated fields (x fastest, then y, then z)
  int nx, ny, nz, nc;
  double lo[3], h[3], ih[3];
  double *field(const char *name);
  void write_vtk(const char *path);

  enum { NVEC = 21 };
  struct GridLanes {                          // grid constants per direction x, y, z (and an idle lane)
    double lo[4], ih[4], n[4];
    int ni[4], str[4];                        // str: cell-index strides 1, nx, nx ny
  };

 private:
  double rho_g, mu_g;
  int couple_every;
  double grav[3];
  bool balance;
  double gfix[3];
  bool frozen, zero_momentum;
  bool simd;                                  // particle passes 4 doubles per AVX2 operation
  int vtk_every;
  std::string vtk_prefix;
  double tol;
  int maxiter;

  // gas state (identical on every rank)
  std::vector<double> eps, u[3], p, flux[3];   // flux[d][c]: eps U on the + face of cell c in d
  std::vector<int> nbr[6];                    // neighbour cells +x -x +y -y +z -z (periodic)
  // work
  std::vector<double> dep;                    // deposit buffer (allreduced), 5 per cell + totals
  std::vector<double> dep8;                   // the deposit: V, K, K vx, K vy (4 per cell), then K vz
  std::vector<double> gath;
  double *d8p, *g8p;                          // dep8, gath at their first 64-byte boundary
  std::vector<double> epsn, acoef, bcoef, ustar[3], cf[3], bvec, dp, pv, qv, gpd[3];
  std::vector<double> Kp;                     // drag coefficient per owned atom (one coupling)
  std::vector<int> wcell;                     // its 8 cells (offsets 8 c) and trilinear weights (one coupling)
  std::vector<double> wwt;
  GridLanes glanes;

  double **fheld;                             // per atom: gas force (drag + pressure gradient), held
  int nmax;

  bool initialised;
  bigint last_couple;
  bigint ncouple, nsteps;
  double cpu_gas, cpu_cpl;
  int cg_last;
  double vec[NVEC];
  double G[3];                                // mean pressure gradient of the last coupling

  void init_gas();
  void couple();
  template <class V> void deposit_pass(double *tail);   // the particle passes (see the .cpp)
  template <class V> void force_pass();
  void deposit_pass_avx2(double *tail);
  void force_pass_avx2();
  void gas_step(double vol_p, double mass_p);
  void pack_deposit();
  void apply_held();
  void remove_half_step_offset();
  int cg_solve(double dtg);
  // spectral preconditioner of the pressure CG (see fix_wetbridge_gas.cpp)
  int st, sa, sb;                             // line-solve direction, the two transformed ones
  double scbar[3];                            // mean face coefficient per direction
  std::vector<double> smua, smub;             // Fourier eigenvalues along a, b
  // transform along a or b on the folded line (cos part: x_0, x_j + x_{n-j}, x_{n/2}; sin part:
  // x_j - x_{n-j}): two dense blocks, cos (ncos x ncos) and sin (nsin x nsin)
  struct SpecDir {
    int ncos, nsin;
    std::vector<double> P[2][2];              // [inverse][sin block]
  };
  SpecDir sdir[2];                            // along a, b
  mutable std::vector<double> sfold;          // folded field (work)
  std::vector<double> sG;                     // pseudo-inverse of 2 - S - S^-1 along t
  std::vector<double> salpha, sscale, sden;   // per mode pair (a, b)
  std::vector<double> sw, zv;                 // work
  mutable std::vector<double> sline;          // one line
  std::vector<double> slane, skept;           // per lane: alpha, scale, 1/(1 - alpha^n), work; lines kept aside
  std::vector<int> sspecial;                  // lanes solved one by one
  void spec_build();
  void spec_setup();
  void spec_transform(int d, bool inverse, const double *x, double *y) const;
  void spec_blocks(int d, const double *P, int mb, int off, const double *x, double *y) const;
  void spec_apply(const double *r, double *z);
  void spec_lines(double *z);
  double apply_A(const std::vector<double> &x, std::vector<double> &y) const;
  void weights(const double *x, int *cell, double *w) const;
};

}  // namespace LAMMPS_NS

#endif
