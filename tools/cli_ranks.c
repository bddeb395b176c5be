/* cli_ranks.c -- the CLI under mpirun (`make mpi`, docs/guide/MPI.md): MPI_Init and
 * Finalize, the srs_mpi handle attached to every context, output from rank 0
 * only, per-process peak RSS under -v. In the normal build (no
 * SRS_WITH_MPI) it is one process and every function is trivial. */
#include "cli.h"

#include <stdio.h>
#include <string.h>

#ifdef SRS_WITH_MPI
#include <fcntl.h>
#include <mpi.h>
#include <stdlib.h>
#include <unistd.h>

static MPI_Comm world;
static srs_mpi *dist;
static int saved_stderr = -1;

int cli_ranks_init(int *argc, char ***argv)
{
    int got;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &got) != MPI_SUCCESS) {
        fprintf(stderr, "srstream: MPI_Init failed\n");
        return -1;
    }
    world = MPI_COMM_WORLD;
    if (srs_mpi_create(&world, &dist)) {
        fprintf(stderr, "srstream: cannot query the MPI communicator\n");
        return -1;
    }
    if (srs_mpi_rank(dist) != 0) {
        /* results and messages come from rank 0; a process failing alone
         * still reports through the saved stderr before the job aborts */
        saved_stderr = dup(STDERR_FILENO);
        int fd = open("/dev/null", O_WRONLY);
        if (fd >= 0) {
            dup2(fd, STDOUT_FILENO);
            dup2(fd, STDERR_FILENO);
            close(fd);
        }
    }
    return 0;
}

int cli_ranks_size(void) { return srs_mpi_size(dist) > 0 ? srs_mpi_size(dist) : 1; }
int cli_ranks_rank(void) { return srs_mpi_rank(dist); }

void cli_ranks_attach(srs_ctx *ctx)
{
    if (ctx && srs_mpi_size(dist) > 1) srs_ctx_set_mpi(ctx, dist);
}

int cli_ranks_share_path(char *path, size_t cap)
{
    if (MPI_Bcast(path, (int)cap, MPI_CHAR, 0, world) != MPI_SUCCESS) return -1;
    path[cap - 1] = '\0';
    if (!path[0]) srs_mpi_agree_failed(dist); /* rank 0 failed, and every process knows */
    return 0;
}

void cli_ranks_barrier(void) { MPI_Barrier(world); }

/* VmHWM of this process in KiB, 0 if unknown */
static long peak_rss_kib(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kib = 0;
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, "VmHWM:", 6)) kib = strtol(line + 6, NULL, 10);
    if (f) fclose(f);
    return kib;
}

int cli_ranks_finish(int rc)
{
    int rank = srs_mpi_rank(dist), size = srs_mpi_size(dist);
    if (size > 1 && rc == CLI_FAIL && !srs_mpi_failure_agreed(dist)) {
        /* the other processes may wait in a collective for this one */
        if (saved_stderr >= 0)
            dprintf(saved_stderr, "srstream: process %d failed alone; aborting the job\n", rank);
        else
            fprintf(stderr, "srstream: process %d failed alone; aborting the job\n", rank);
        MPI_Abort(world, rc);
    }
    if (rc != CLI_USAGE) {
        long mine = peak_rss_kib(), *all = rank == 0 ? calloc((size_t)size, sizeof *all) : NULL;
        MPI_Gather(&mine, 1, MPI_LONG, all, 1, MPI_LONG, 0, world);
        if (all && cli_g.verbose && !cli_g.quiet)
            for (int r = 0; r < size; r++)
                fprintf(stderr, "srstream %s: process %d of %d: peak RSS %.1f MiB\n",
                        cli_g.cmd ? cli_g.cmd : "", r, size, all[r] / 1024.0);
        free(all);
    }
    srs_mpi_free(dist);
    dist = NULL;
    MPI_Finalize();
    return rc;
}
#else
int cli_ranks_init(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    return 0;
}
int cli_ranks_size(void) { return 1; }
int cli_ranks_rank(void) { return 0; }
void cli_ranks_attach(srs_ctx *ctx) { (void)ctx; }
int cli_ranks_share_path(char *path, size_t cap)
{
    (void)path, (void)cap;
    return 0;
}
void cli_ranks_barrier(void) {}
int cli_ranks_finish(int rc) { return rc; }
#endif

int cli_ranks_command_ok(const char *cmd)
{
    return cli_ranks_size() == 1 || !strcmp(cmd, "analyze") || !strcmp(cmd, "forward") ||
           !strcmp(cmd, "inverse");
}
