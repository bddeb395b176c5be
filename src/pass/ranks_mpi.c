/*
 * ranks_mpi.c -- ranks.h's transport on an MPI communicator. Compiled only by
 * `make mpi` (mpicc, -DSRS_WITH_MPI); the normal build has no MPI at all.
 * Counts above INT_MAX bytes per message are refused: ranks.c checks the
 * collectives' counts and sends large data in chunks.
 */
#ifdef SRS_WITH_MPI
#include "pass/ranks_mpi.h"

#include <limits.h>
#include <mpi.h>
#include <stdlib.h>

static MPI_Comm comm_of(void *c) { return *(MPI_Comm *)c; }

static int ok(int e) { return e == MPI_SUCCESS ? 0 : -1; }

static int m_barrier(void *c) { return ok(MPI_Barrier(comm_of(c))); }

static int m_min_int(void *c, int in, int *out)
{
    return ok(MPI_Allreduce(&in, out, 1, MPI_INT, MPI_MIN, comm_of(c)));
}

static int m_sum_u64(void *c, uint64_t *v, size_t n)
{
    if (n > INT_MAX) return -1;
    return ok(MPI_Allreduce(MPI_IN_PLACE, v, (int)n, MPI_UINT64_T, MPI_SUM, comm_of(c)));
}

static int m_bcast(void *c, void *buf, size_t bytes, int root)
{
    if (bytes > INT_MAX) return -1;
    return ok(MPI_Bcast(buf, (int)bytes, MPI_BYTE, root, comm_of(c)));
}

static int m_allgatherv(void *c, const void *send, int bytes, void *recv, const int *cnt,
                        const int *displ)
{
    int me;
    MPI_Comm_rank(comm_of(c), &me);
    const void *sp = send == (const char *)recv + displ[me] ? MPI_IN_PLACE : send;
    return ok(MPI_Allgatherv(sp, bytes, MPI_BYTE, recv, cnt, displ, MPI_BYTE, comm_of(c)));
}

static int m_alltoallv(void *c, const void *send, const int *scnt, const int *sdispl, void *recv,
                       const int *rcnt, const int *rdispl)
{
    return ok(MPI_Alltoallv(send, scnt, sdispl, MPI_BYTE, recv, rcnt, rdispl, MPI_BYTE,
                            comm_of(c)));
}

static int m_send(void *c, const void *buf, size_t bytes, int to)
{
    if (bytes > INT_MAX) return -1;
    return ok(MPI_Send(buf, (int)bytes, MPI_BYTE, to, 7, comm_of(c)));
}

static int m_recv(void *c, void *buf, size_t bytes, int from)
{
    if (bytes > INT_MAX) return -1;
    return ok(MPI_Recv(buf, (int)bytes, MPI_BYTE, from, 7, comm_of(c), MPI_STATUS_IGNORE));
}

static const srs_ranks_ops mpi_ops = {m_barrier, m_min_int, m_sum_u64, m_bcast,
                                     m_allgatherv, m_alltoallv, m_send, m_recv};

int srs_ranks_mpi_init(srs_ranks *d, void *comm)
{
    MPI_Comm c = comm_of(comm);
    MPI_Comm_set_errhandler(c, MPI_ERRORS_RETURN);
    d->ops = &mpi_ops;
    d->comm = comm;
    if (MPI_Comm_rank(c, &d->rank) != MPI_SUCCESS || MPI_Comm_size(c, &d->size) != MPI_SUCCESS)
        return SRS_E_IO;
    const char *p = getenv("SRS_RANKS_POISON");
    d->poison = p && *p == '1';
    d->agreed_failure = 0;
    d->plan_nf = 0;
    d->first = NULL;
    return SRS_OK;
}
#else
/* The normal build has no MPI: this translation unit is empty by design. */
typedef int srs_ranks_mpi_unused;
#endif
