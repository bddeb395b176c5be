/*
 * convert_server.c -- libsrstream serving many conversion jobs at once: a
 * pool of worker threads takes jobs from a shared queue, and every job runs
 * in its own srs_ctx (own limits, own error message), entirely in memory:
 *
 *   generate (.srm) -> export (OBJ, PLY or OFF) -> import (.srm)
 *     -> verify -> forward transform (.srw) -> inverse (.srm)
 *
 * The jobs are first run one after the other on the main thread, as the
 * reference; then through the pool. Every output of every job must be byte
 * for byte the same in both runs (the library keeps no global state and its
 * results do not depend on threads): the program says which job differs and
 * exits 1 otherwise, or 2 on a usage error.
 *
 *   usage: convert_server [-t THREADS] [-n JOBS] [-l MAX_LEVELS] [-q]
 *   cc -Iinclude examples/convert_server.c build/libsrstream.a -lzstd -lxxhash -lm -pthread
 */
#include "srstream.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { STAGES = 4 }; /* outputs kept per job: mesh text, .srm, .srw, rebuilt .srm */
static const char *const stage_name[STAGES] = {"exported mesh", "imported .srm", ".srw", "inverse .srm"};

typedef struct {
    unsigned id;
    srs_generate_options gen;
    srs_format format;
    int binary;
    int threads;        /* srs_ctx_set_threads for this job */
    uint64_t budget;    /* memory budget: small ones make the transform spill */
    /* results */
    int rc;
    char message[256];
    unsigned char *out[STAGES];
    size_t len[STAGES];
} job;

typedef struct {
    pthread_mutex_t lock;
    job *jobs;
    unsigned njobs, next;
} queue;

static const char *const bases[] = {"tetrahedron", "octahedron", "icosahedron", "torus", "disk", "bipyramid:5"};

static void job_init(job *j, unsigned id, unsigned max_levels)
{
    memset(j, 0, sizeof *j);
    j->id = id;
    j->gen.base = bases[id % 6];
    j->gen.levels = 1 + id % max_levels;
    j->gen.seed = 1000 + id;
    j->gen.butterfly = id % 4 == 3;
    j->gen.detail = id % 8 == 7;
    j->gen.float32 = id % 5 == 1;
    j->gen.zstd_level = id % 3 == 2 ? 3 : 0;
    j->format = (srs_format)(SRS_FORMAT_OBJ + id % 3);
    j->binary = j->format == SRS_FORMAT_PLY && id % 2;
    j->threads = 1 + id % 2;
    j->budget = id % 4 == 1 ? 4096 : 0;
}

/* Keeps a copy of a result (the job's context is freed before comparison). */
static int keep(job *j, int stage, const srs_output *o)
{
    j->out[stage] = malloc(o->size ? o->size : 1);
    if (!j->out[stage]) return SRS_E_NOMEM;
    memcpy(j->out[stage], o->data, o->size);
    j->len[stage] = o->size;
    return SRS_OK;
}

/* Runs the whole pipeline of one job in a context of its own. */
static void job_run(job *j)
{
    srs_ctx *ctx = srs_ctx_create(NULL);
    if (!ctx) { j->rc = SRS_E_NOMEM; return; }
    srs_limits lim = srs_ctx_limits(ctx);
    if (j->budget) lim.mem_budget = j->budget;
    srs_ctx_set_limits(ctx, &lim);
    srs_ctx_set_threads(ctx, j->threads);

    srs_output srm = srs_output_dynamic(), mesh = srs_output_dynamic(), srm2 = srs_output_dynamic();
    srs_output srw = srs_output_dynamic(), srm3 = srs_output_dynamic();
    srs_export_options eo = {0};
    eo.format = j->format;
    eo.binary = j->binary;
    srs_input in;
    int rc = srs_generate(ctx, &j->gen, &srm);
    if (!rc) { in = srs_input_memory(srm.data, srm.size); rc = srs_export(ctx, &in, &eo, &mesh); }
    if (!rc) { in = srs_input_memory(mesh.data, mesh.size); rc = srs_import(ctx, &in, SRS_FORMAT_AUTO, NULL, &srm2); }
    if (!rc) { in = srs_input_memory(srm2.data, srm2.size); rc = srs_verify(ctx, &in, NULL); }
    if (!rc) rc = srs_forward(ctx, &in, NULL, &srw);
    if (!rc) { in = srs_input_memory(srw.data, srw.size); rc = srs_inverse(ctx, &in, NULL, &srm3); }
    if (!rc) rc = keep(j, 0, &mesh);
    if (!rc) rc = keep(j, 1, &srm2);
    if (!rc) rc = keep(j, 2, &srw);
    if (!rc) rc = keep(j, 3, &srm3);
    j->rc = rc;
    if (rc) snprintf(j->message, sizeof j->message, "%s: %s", srs_error_name(rc), srs_ctx_message(ctx));
    srs_output *all[] = {&srm, &mesh, &srm2, &srw, &srm3};
    for (size_t k = 0; k < sizeof all / sizeof all[0]; k++) srs_output_free(ctx, all[k]);
    srs_ctx_free(ctx);
}

static void *worker(void *arg)
{
    queue *q = arg;
    for (;;) {
        pthread_mutex_lock(&q->lock);
        unsigned i = q->next < q->njobs ? q->next++ : q->njobs;
        pthread_mutex_unlock(&q->lock);
        if (i == q->njobs) return NULL;
        job_run(&q->jobs[i]);
    }
}

static void jobs_free(job *jobs, unsigned n)
{
    for (unsigned i = 0; i < n; i++)
        for (int s = 0; s < STAGES; s++) free(jobs[i].out[s]);
    free(jobs);
}

/* Both runs must agree on every byte; failures are failures in both. */
static int compare(const job *ref, const job *got, unsigned n, int quiet)
{
    int bad = 0;
    for (unsigned i = 0; i < n; i++) {
        if (ref[i].rc || got[i].rc) {
            fprintf(stderr, "job %u failed: %s%s\n", i, ref[i].rc ? "sequential: " : "pooled: ",
                    ref[i].rc ? ref[i].message : got[i].message);
            bad = 1;
            continue;
        }
        for (int s = 0; s < STAGES; s++)
            if (ref[i].len[s] != got[i].len[s] || memcmp(ref[i].out[s], got[i].out[s], ref[i].len[s])) {
                fprintf(stderr, "job %u (%s, %u levels): %s differs (%zu vs %zu bytes)\n", i,
                        ref[i].gen.base, ref[i].gen.levels, stage_name[s], ref[i].len[s], got[i].len[s]);
                bad = 1;
            }
        if (!quiet)
            printf("job %2u %-12s %u levels: %zu-byte mesh, %zu-byte .srm, %zu-byte .srw: identical\n", i,
                   ref[i].gen.base, ref[i].gen.levels, ref[i].len[0], ref[i].len[1], ref[i].len[2]);
    }
    return bad;
}

static int parse_args(int argc, char **argv, unsigned *threads, unsigned *njobs, unsigned *levels, int *quiet)
{
    for (int i = 1; i < argc; i++) {
        unsigned *dst = !strcmp(argv[i], "-t") ? threads : !strcmp(argv[i], "-n") ? njobs
                      : !strcmp(argv[i], "-l") ? levels : NULL;
        if (!strcmp(argv[i], "-q")) { *quiet = 1; continue; }
        if (!dst || i + 1 >= argc) return -1;
        char *end;
        unsigned long v = strtoul(argv[++i], &end, 10);
        if (*end || v == 0 || v > 1000) return -1;
        *dst = (unsigned)v;
    }
    return *levels > 6 ? -1 : 0;
}

int main(int argc, char **argv)
{
    unsigned threads = 4, njobs = 20, levels = 3;
    int quiet = 0;
    if (parse_args(argc, argv, &threads, &njobs, &levels, &quiet)) {
        fprintf(stderr, "usage: convert_server [-t THREADS] [-n JOBS] [-l MAX_LEVELS 1..6] [-q]\n");
        return 2;
    }
    job *ref = calloc(njobs, sizeof *ref), *got = calloc(njobs, sizeof *got);
    pthread_t *tid = calloc(threads, sizeof *tid);
    if (!ref || !got || !tid) { fprintf(stderr, "convert_server: out of memory\n"); return 1; }
    for (unsigned i = 0; i < njobs; i++) {
        job_init(&ref[i], i, levels);
        job_init(&got[i], i, levels);
        job_run(&ref[i]);
    }
    queue q = {PTHREAD_MUTEX_INITIALIZER, got, njobs, 0};
    unsigned started = 0;
    for (; started < threads; started++)
        if (pthread_create(&tid[started], NULL, worker, &q)) break;
    if (started == 0) worker(&q);
    for (unsigned t = 0; t < started; t++) pthread_join(tid[t], NULL);
    int bad = compare(ref, got, njobs, quiet);
    printf("%u jobs on %u threads: %s\n", njobs, started ? started : 1,
           bad ? "MISMATCH or failure" : "all outputs identical to the sequential run");
    jobs_free(ref, njobs);
    jobs_free(got, njobs);
    free(tid);
    return bad ? 1 : 0;
}
