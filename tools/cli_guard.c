/* cli_guard.c -- messages that say what to run next: an input of the wrong
 * kind named by its first bytes, an output whose name promises another
 * format, and what an import left out. */
#include "cli.h"

#include <ctype.h>
#include <fcntl.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

static const char *kind_name(srs_sniffed k)
{
    switch (k) {
    case SRS_SNIFF_OBJ: return "an OBJ mesh";
    case SRS_SNIFF_PLY: return "a PLY mesh";
    case SRS_SNIFF_OFF: return "an OFF mesh";
    case SRS_SNIFF_SRM: return "a .srm geometry file";
    case SRS_SNIFF_SRW: return "a .srw wavelet file";
    case SRS_SNIFF_SRZ: return "a .srz stream";
    default: return "an unknown file";
    }
}

static int is_mesh(srs_sniffed k)
{
    return k == SRS_SNIFF_OBJ || k == SRS_SNIFF_PLY || k == SRS_SNIFF_OFF;
}

int cli_guard_input(const char *cmd, const char *path, unsigned want)
{
    /* stdin cannot be peeked at without taking the bytes from the library;
     * its errors come from the library instead */
    if (!path || !strcmp(path, "-")) return CLI_OK;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return CLI_OK; /* the command reports why */
    unsigned char head[512];
    ssize_t n = pread(fd, head, sizeof head, 0);
    close(fd);
    if (n <= 0) return CLI_OK;
    srs_sniffed k = srs_sniff(head, (size_t)n);
    if (k == SRS_SNIFF_UNKNOWN || (want & CLI_WANT(k))) return CLI_OK;
    if (is_mesh(k) && (want & CLI_WANT_MESH) == 0)
        return cli_errorf(cmd, "%s is %s, not a container: run `srstream import` first", path, kind_name(k));
    if (want == CLI_WANT(SRS_SNIFF_SRZ))
        return cli_errorf(cmd, "%s is %s, not a .srz stream: run `srstream encode` first", path, kind_name(k));
    if (k == SRS_SNIFF_SRM && (want & CLI_WANT_MESH))
        return cli_errorf(cmd, "%s is %s, imported already (`srstream export` gives back a mesh)", path,
                          kind_name(k));
    if (k == SRS_SNIFF_SRZ) return cli_errorf(cmd, "%s is %s: run `srstream decode` first", path, kind_name(k));
    if (k == SRS_SNIFF_SRW)
        return cli_errorf(cmd, "%s is %s where a geometry (.srm) file is expected: run `srstream inverse` first",
                          path, kind_name(k));
    if (k == SRS_SNIFF_SRM && (want & CLI_WANT(SRS_SNIFF_SRW)))
        return cli_errorf(cmd, "%s is %s where a wavelet (.srw) file is expected: run `srstream forward` first",
                          path, kind_name(k));
    return CLI_OK;
}

/* The extension of path without the dot, or "" */
static const char *ext_of(const char *path)
{
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    return dot && (!slash || dot > slash) && dot[1] ? dot + 1 : "";
}

static int in_list(const char *word, const char *list)
{
    size_t n = strlen(word);
    for (const char *p = list; *p;) {
        size_t m = strcspn(p, " ");
        if (m == n && !strncasecmp(p, word, n)) return 1;
        p += m;
        while (*p == ' ') p++;
    }
    return 0;
}

int cli_guard_output(const char *cmd, const char *path, const char *writes, int explicit_format)
{
    if (!path || !strcmp(path, "-") || explicit_format) return CLI_OK;
    const char *e = ext_of(path);
    /* only names that promise another of the formats srstream reads are a
     * mistake; any other name may be what the user wants */
    if (!in_list(e, "srm srw srz obj ply off") || in_list(e, writes)) return CLI_OK;
    char first[8];
    size_t m = strcspn(writes, " ");
    snprintf(first, sizeof first, "%.*s", (int)(m < 7 ? m : 7), writes);
    int container = in_list(first, "srm srw srz");
    return cli_usage(cmd, "'%s' is named .%s but this writes %s%s: name it .%s, or give --format %s to keep the name",
                     path, e, container ? "a ." : "an ", container ? first : "OBJ, PLY or OFF mesh", first, first);
}

int cli_guard_second_input(const char *cmd, const char *arg)
{
    return cli_usage(cmd, "two inputs given: did you mean -o %s?", arg);
}

void cli_note_dropped(const char *cmd, unsigned dropped)
{
    static const struct { unsigned bit; const char *what; } names[] = {
        {SRS_DROPPED_NORMALS, "vertex normals"},
        {SRS_DROPPED_TEXCOORDS, "texture coordinates"},
        {SRS_DROPPED_COLOURS, "colours"},
        {SRS_DROPPED_OTHER, "other attributes"},
    };
    const char *w[4];
    int n = 0;
    for (int i = 0; i < 4; i++)
        if (dropped & names[i].bit) w[n++] = names[i].what;
    if (!n) return;
    char list[160] = "";
    for (int i = 0; i < n; i++) {
        size_t l = strlen(list);
        snprintf(list + l, sizeof list - l, "%s%s", i == 0 ? "" : i == n - 1 ? " and " : ", ", w[i]);
    }
    cli_note(0, cmd, "dropped %s (srstream keeps positions only)", list);
}
