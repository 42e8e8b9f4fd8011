/* bench/parallel/latency.c: MPI latencies that a decomposed DEM would pay
 * every sub-step (docs/parallel.md, "A model for 30 and 1,000 cores"): a
 * ping-pong of a message of B bytes between ranks 0 and 1 (one ghost
 * exchange with one neighbour), and an allreduce of one double (the
 * "does anyone need a neighbour-list rebuild" vote).
 *
 *   mpicc -O2 latency.c -o latency && mpirun -np 2 ./latency [BYTES ...]
 *
 * bench/parallel/run builds and runs it after its runs.
 */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>

static double pingpong(int rank, int bytes, int reps)
{
    char* buf = calloc(bytes > 0 ? bytes : 1, 1);
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    for (int i = 0; i < reps; ++i) {
        if (rank == 0) {
            MPI_Send(buf, bytes, MPI_CHAR, 1, 7, MPI_COMM_WORLD);
            MPI_Recv(buf, bytes, MPI_CHAR, 1, 7, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        } else if (rank == 1) {
            MPI_Recv(buf, bytes, MPI_CHAR, 0, 7, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            MPI_Send(buf, bytes, MPI_CHAR, 0, 7, MPI_COMM_WORLD);
        }
    }
    const double t = (MPI_Wtime() - t0)/(2.0*reps);
    free(buf);
    return t;
}

int main(int argc, char** argv)
{
    MPI_Init(&argc, &argv);
    int rank, size;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (size < 2) {
        if (rank == 0) fprintf(stderr, "latency: run on 2 or more ranks (mpirun -np 2)\n");
        MPI_Finalize();
        return 1;
    }
    int sizes[16] = {8, 7200, 72000, 720000};
    int n = 4;
    if (argc > 1) {
        n = 0;
        for (int i = 1; i < argc && n < 16; ++i) sizes[n++] = atoi(argv[i]);
    }
    pingpong(rank, 8, 1000);   /* warm-up: connections, caches */
    for (int k = 0; k < n; ++k) {
        const int reps = sizes[k] > 100000 ? 200 : 2000;
        const double t = pingpong(rank, sizes[k], reps);
        if (rank == 0) printf("one-way message of %d bytes: %.2f us\n", sizes[k], 1e6*t);
    }
    const int reps = 5000;
    double x = rank, y = 0;
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    for (int i = 0; i < reps; ++i) MPI_Allreduce(&x, &y, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    const double t = (MPI_Wtime() - t0)/reps;
    if (rank == 0) printf("allreduce of one double on %d ranks: %.2f us\n", size, 1e6*t);
    MPI_Finalize();
    return 0;
}
