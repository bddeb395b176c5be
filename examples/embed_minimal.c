/* embed_minimal.c -- the smallest embedding of libsrstream: import an OBJ
 * held in memory into a .srm held in memory, then print what it holds.
 *   cc -Iinclude examples/embed_minimal.c build/libsrstream.a -lzstd -lxxhash -lm -pthread */
#include "srstream.h"
#include <stdio.h>

/* A tetrahedron subdivided once (1-to-4): 10 vertices, 16 faces. */
static const char obj[] =
    "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 0 0\nv 0 0 -1\nv 0 1 0\nv 0 0 1\nv 0 -1 0\nv -1 0 0\n"
    "f 1 5 7\nf 5 2 6\nf 7 6 3\nf 5 6 7\nf 1 8 5\nf 8 4 9\nf 5 9 2\nf 8 9 5\n"
    "f 1 7 8\nf 7 3 10\nf 8 10 4\nf 7 10 8\nf 2 9 6\nf 9 4 10\nf 6 10 3\nf 9 10 6\n";

int main(void)
{
    srs_ctx *ctx = srs_ctx_create(NULL); /* malloc/free, default limits */
    if (!ctx) return 1;
    srs_input in = srs_input_memory(obj, sizeof obj - 1);
    srs_output srm = srs_output_dynamic(); /* the library allocates the result */
    srs_file_summary s;
    int rc = srs_import(ctx, &in, SRS_FORMAT_OBJ, NULL, &srm);
    if (rc == SRS_OK) {
        srs_input back = srs_input_memory(srm.data, srm.size);
        rc = srs_info(ctx, &back, &s);
    }
    if (rc == SRS_OK)
        printf("%zu bytes of .srm: %u level(s), base %u vertices / %u faces, %llu vertices\n",
               srm.size, s.levels, s.base_vertices, s.base_faces, (unsigned long long)s.vertices);
    else
        fprintf(stderr, "embed_minimal: %s: %s\n", srs_error_name(rc), srs_ctx_message(ctx));
    srs_output_free(ctx, &srm);
    srs_ctx_free(ctx);
    return rc == SRS_OK ? 0 : 1;
}
