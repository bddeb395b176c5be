/*
 * dist_mpi.h -- the MPI transport of dist.h (dist_mpi.c, `make mpi` only).
 */
#ifndef SRS_DIST_MPI_H
#define SRS_DIST_MPI_H

#include "dist.h"

/* Fills d for the communicator *comm (an MPI_Comm the caller keeps alive):
 * rank, size, the transport; MPI errors are returned, not fatal.
 * SRS_DIST_POISON=1 in the environment turns on dist.h's poison check. */
int srs_dist_mpi_init(srs_dist *d, void *comm);

#endif
