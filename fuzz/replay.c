/*
 * replay.c -- a plain main() for a fuzz target: runs its
 * LLVMFuzzerTestOneInput over every file of fuzz/corpus/<target>/ and
 * fuzz/regress/<target>/ (or over the files and directories given as
 * arguments), so `make tests` replays every seed and every crash ever found
 * without libFuzzer. One "test" per input: it passes when the target returns;
 * a crash or a sanitizer report aborts the binary, which the test runner
 * counts as a failure (the last "replay" line names the input).
 *
 * Build: cc -DFUZZ_TARGET='"srm"' -DFUZZ_DIR='"/abs/fuzz"' replay.c fuzz_srm.c ...
 * $SRS_FUZZ_DIR overrides FUZZ_DIR.
 */
#include "fuzz.h"

#include <dirent.h>
#include <errno.h>
#include <string.h>
#include <sys/stat.h>

#ifndef FUZZ_TARGET
#error "define FUZZ_TARGET as the target's name, e.g. \"srm\""
#endif
#ifndef FUZZ_DIR
#define FUZZ_DIR "fuzz"
#endif

static int passed, failed, skipped;

static uint8_t *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, n = 0;
    uint8_t *buf = malloc(cap);
    for (size_t k; buf && (k = fread(buf + n, 1, cap - n, f)) > 0;) {
        n += k;
        if (n == cap) {
            uint8_t *nb = realloc(buf, cap *= 2);
            if (!nb) free(buf);
            buf = nb;
        }
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) { free(buf); return NULL; }
    *len = n;
    return buf;
}

static void replay_file(const char *path)
{
    size_t len = 0;
    uint8_t *data = read_all(path, &len);
    if (!data) {
        printf("FAIL %s: cannot read: %s\n", path, strerror(errno));
        failed++;
        return;
    }
    /* announced first, so that the input that crashes is the last line */
    printf("replay %s (%zu bytes)\n", path, len);
    fflush(stdout);
    LLVMFuzzerTestOneInput(data, len);
    free(data);
    passed++;
}

static int is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* Every regular file of dir in name order (deterministic); returns how many. */
static int replay_dir(const char *dir)
{
    struct dirent **ents;
    int n = scandir(dir, &ents, NULL, alphasort), count = 0;
    if (n < 0) return 0;
    for (int i = 0; i < n; i++) {
        char path[4096];
        if (ents[i]->d_name[0] != '.' &&
            (size_t)snprintf(path, sizeof path, "%s/%s", dir, ents[i]->d_name) < sizeof path &&
            !is_dir(path)) {
            replay_file(path);
            count++;
        }
        free(ents[i]);
    }
    free(ents);
    return count;
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        for (int i = 1; i < argc; i++) {
            if (is_dir(argv[i])) replay_dir(argv[i]);
            else replay_file(argv[i]);
        }
    } else {
        const char *root = getenv("SRS_FUZZ_DIR");
        const char *sub[] = {"corpus", "regress"};
        if (!root || !*root) root = FUZZ_DIR;
        for (int s = 0; s < 2; s++) {
            char dir[4096];
            snprintf(dir, sizeof dir, "%s/%s/%s", root, sub[s], FUZZ_TARGET);
            if (replay_dir(dir) == 0 && s == 0) {
                printf("skip %s: no inputs in %s\n", FUZZ_TARGET, dir);
                skipped++;
            }
        }
    }
    printf("%d passed, %d failed, %d skipped\n", passed, failed, skipped);
    return failed ? 1 : 0;
}
