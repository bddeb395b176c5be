/*
 * ranks_mpi.h -- the MPI transport of ranks.h (ranks_mpi.c, `make mpi` only).
 */
#ifndef SRS_RANKS_MPI_H
#define SRS_RANKS_MPI_H

#include "pass/ranks.h"

/* Fills d for the communicator *comm (an MPI_Comm the caller keeps alive):
 * rank, size, the transport; MPI errors are returned, not fatal.
 * SRS_RANKS_POISON=1 in the environment turns on ranks.h's poison check. */
int srs_ranks_mpi_init(srs_ranks *d, void *comm);

#endif
