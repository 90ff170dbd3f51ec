/* gelos-train-mpi: gelos train over MPI ranks. Every rank reads the
 * corpus; each computes the records of its share of the takes (take i on
 * rank i % size) and an MPI_Allreduce sums them at every pass, so every
 * rank runs the same M-steps and rank 0 writes the models, byte for byte
 * those of one process.
 *
 *   mpirun -n K gelos-train-mpi CORPUS [--stream face|head|all] [--jobs N] */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_hsmm.h"

static int allreduce(void *ud, double *buf, size_t n)
{
    (void)ud;
    /* in chunks: MPI counts are int */
    for (size_t at = 0; at < n;) {
        size_t k = n - at < (size_t)1 << 28 ? n - at : (size_t)1 << 28;
        if (MPI_Allreduce(MPI_IN_PLACE, buf + at, (int)k, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD) !=
            MPI_SUCCESS)
            return 1;
        at += k;
    }
    return 0;
}

static int usage(int rank)
{
    if (rank == 0)
        fprintf(stderr, "usage: mpirun -n K gelos-train-mpi CORPUS [--stream face|head|all] "
                        "[--jobs N] [--no-htsvoice]\n");
    return 2;
}

int main(int argc, char **argv)
{
    const char *corpus = NULL, *streams[2] = {"face", "head"};
    size_t n_streams = 2, jobs = 1;
    int rank = 0, size = 1, rc = 0, htsvoice = 1;

    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    for (int i = 1; i < argc; i++) {
        if ((strcmp(argv[i], "--stream") == 0 || strcmp(argv[i], "-s") == 0) && i + 1 < argc) {
            const char *v = argv[++i];
            if (strcmp(v, "face") == 0 || strcmp(v, "head") == 0) {
                streams[0] = v;
                n_streams = 1;
            } else if (strcmp(v, "all") != 0) {
                rc = usage(rank);
            }
        } else if ((strcmp(argv[i], "--jobs") == 0 || strcmp(argv[i], "-j") == 0) && i + 1 < argc) {
            jobs = (size_t)strtoul(argv[++i], NULL, 10);
            if (jobs < 1 || jobs > 64)
                rc = usage(rank);
        } else if (strcmp(argv[i], "--no-htsvoice") == 0) {
            htsvoice = 0;
        } else if (argv[i][0] != '-' && !corpus) {
            corpus = argv[i];
        } else {
            rc = usage(rank);
        }
    }
    if (!corpus && !rc)
        rc = usage(rank);
    for (size_t i = 0; i < n_streams && !rc; i++) {
        gelos_train_opts o;
        gelos_train_corpus_run run;
        gelos_train_corpus_summary s;
        gelos_diag d;
        gelos_status st;

        gelos_train_opts_default(&o);
        o.n_states = 0;
        o.jobs = jobs;
        o.shard_index = (size_t)rank;
        o.shard_count = (size_t)size;
        o.reduce = allreduce;
        memset(&run, 0, sizeof run);
        run.htsvoice = htsvoice;
        run.no_write = rank != 0;
        gelos_diag_init(&d);
        st = gelos_train_corpus(corpus, streams[i], &o, &run, &s, &d);
        if (st != GELOS_OK) {
            char buf[2048];
            gelos_diag_format(&d, buf, sizeof buf);
            fprintf(stderr, "gelos-train-mpi (rank %d): %s\n", rank, buf);
            rc = 1;
            MPI_Abort(MPI_COMM_WORLD, 1);
        } else if (rank == 0) {
            printf("train %s on %d ranks: %zu takes, %zu contexts; models: %s/\n", s.stream, size,
                   s.n_train, s.log.n_contexts, s.out_dir);
        }
        gelos_train_log_free(&s.log);
    }
    MPI_Finalize();
    return rc;
}
