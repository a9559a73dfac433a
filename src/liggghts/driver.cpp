/* wetbridge-liggghts: LIGGGHTS 3.8 with fix wet/bridge registered; same command line as
   liggghts (e.g. mpirun -np 2 wetbridge-liggghts -in in.script).
   Benchmarks: with WETBRIDGE_TIMED_INPUT=file set, that file is run after the main input and
   its CPU time (this process, all threads) and wall time are printed as one line
     wetbridge timed input: cpu_max S cpu_sum S wall S
   (cpu_max: the largest over the ranks), so that costs compare on a machine shared with
   other jobs (wall time there depends on the scheduler). */
#include <mpi.h>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include "lammps.h"
#include "input.h"

extern "C" int wetbridge_register(void *);

/* the timed input, in a function of its own: valgrind --toggle-collect=wetbridge_timed_input counts
   its instructions only (scripts/bench_dem.py --callgrind) */
extern "C" __attribute__((noinline)) void wetbridge_timed_input(LAMMPS_NS::LAMMPS *lmp, const char *file) {
  lmp->input->file(file);
}

static double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  LAMMPS_NS::LAMMPS *lmp = new LAMMPS_NS::LAMMPS(argc, argv, MPI_COMM_WORLD);
  wetbridge_register(lmp);
  lmp->input->file();
  const char *timed = getenv("WETBRIDGE_TIMED_INPUT");
  if (timed && *timed) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double c0 = cpu_seconds(), w0 = MPI_Wtime();
    wetbridge_timed_input(lmp, timed);
    const double c = cpu_seconds() - c0, w = MPI_Wtime() - w0;
    double cmax = 0.0, csum = 0.0;
    MPI_Reduce(&c, &cmax, 1, MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
    MPI_Reduce(&c, &csum, 1, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (rank == 0) {
      printf("wetbridge timed input: cpu_max %.6f cpu_sum %.6f wall %.6f\n", cmax, csum, w);
      fflush(stdout);
    }
  }
  delete lmp;
  MPI_Finalize();
  return 0;
}
