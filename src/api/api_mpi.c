/* api_mpi.c -- srs_mpi (srstream.h): the MPI transport of ranks.h behind a
 * public handle. Without SRS_WITH_MPI the library has no transport and
 * srs_mpi_create says so. */
#include "api/api_io.h"
#include "pass/ranks.h"
#ifdef SRS_WITH_MPI
#include "pass/ranks_mpi.h"
#endif

#include <stdlib.h>
#include <string.h>

struct srs_mpi_s {
    srs_ranks ranks;
};

int srs_mpi_create(void *comm, srs_mpi **out)
{
    if (!out) return SRS_E_ARG;
    *out = NULL;
    if (!comm) return SRS_E_ARG;
#ifdef SRS_WITH_MPI
    /* no context to allocate with: the handle lives outside any context */
    srs_mpi *m = calloc(1, sizeof *m);
    if (!m) return SRS_E_NOMEM;
    int rc = srs_ranks_mpi_init(&m->ranks, comm);
    if (rc) {
        free(m);
        return rc;
    }
    *out = m;
    return SRS_OK;
#else
    return SRS_E_UNSUPPORTED;
#endif
}

void srs_mpi_free(srs_mpi *m)
{
    if (!m) return;
    free(m);
}

int srs_ctx_set_mpi(srs_ctx *ctx, srs_mpi *m)
{
    if (!ctx) return SRS_E_ARG;
    srs_ctx_set_ranks(ctx, m ? &m->ranks : NULL);
    return SRS_OK;
}

int srs_mpi_rank(const srs_mpi *m) { return m ? m->ranks.rank : 0; }
int srs_mpi_size(const srs_mpi *m) { return m ? m->ranks.size : 1; }
void srs_mpi_agree_failed(srs_mpi *m)
{
    if (m) m->ranks.agreed_failure = 1;
}
int srs_mpi_failure_agreed(const srs_mpi *m) { return m ? m->ranks.agreed_failure : 0; }
