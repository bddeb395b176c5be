/*
 * basecode_conn.c -- the connectivity of the base mesh by a face traversal
 * in the manner of Edgebreaker (Rossignac 1999), extended to boundaries,
 * handles and several components (docs/spec/BASECODE.md §2).
 *
 * The faces already met form a region; its border is a set of loops of
 * "gates": half-edges of met faces whose other side has not been met. The
 * traversal stands on one gate and codes what lies across it: nothing (B,
 * a boundary edge of the mesh), or a face whose third vertex is new (C),
 * the start of the previous gate (L), the end of the next one (R), both
 * (E: the loop closes), or a vertex elsewhere on the border (S, with a
 * reference to it: that splits a loop, or joins two loops at a handle).
 * Encoder and decoder run this one function; the encoder derives each
 * symbol from the mesh, both apply it to the same loops.
 */
#include "coder/basecode.h"

#define NIL SRS_NONE

enum { SYM_C, SYM_R, SYM_L, SYM_E, SYM_S, SYM_B, NSYM };

typedef struct {
    uint32_t cap, used;
    /* gate e: from[e] -> to[e] (new vertex numbers); loop links next/prev;
     * per-vertex lists of the live gates leaving (o*) and entering (i*) it */
    uint32_t *from, *to, *next, *prev, *onext, *oprev, *inext, *iprev, *he;
    uint8_t *alive;
    uint32_t *ohead, *ihead; /* nv */
    uint32_t *stack, sp;
    /* encoder */
    const srs_basemesh *m;
    uint32_t *he2el; /* 3 nf: the gate of a half-edge */
    uint8_t *fdone;  /* nf, old numbers */
    uint32_t *vnew;  /* nv: old -> new */
    srs_rc_model sym[NSYM + 1][NSYM - 1], kind, dist[SRS_BIO_EG], occ[SRS_BIO_EG];
} trav;

static void vlist_add(uint32_t *head, uint32_t *nx, uint32_t *pv, uint32_t v, uint32_t e)
{
    nx[e] = head[v];
    pv[e] = NIL;
    if (head[v] != NIL) pv[head[v]] = e;
    head[v] = e;
}

static void vlist_del(uint32_t *head, uint32_t *nx, uint32_t *pv, uint32_t v, uint32_t e)
{
    if (pv[e] != NIL) nx[pv[e]] = nx[e];
    else head[v] = nx[e];
    if (nx[e] != NIL) pv[nx[e]] = pv[e];
}

static uint32_t gate_new(trav *t, uint32_t a, uint32_t b, uint32_t he)
{
    if (t->used == t->cap) return NIL;
    uint32_t e = t->used++;
    t->from[e] = a, t->to[e] = b, t->he[e] = he, t->alive[e] = 1;
    t->next[e] = t->prev[e] = e;
    vlist_add(t->ohead, t->onext, t->oprev, a, e);
    vlist_add(t->ihead, t->inext, t->iprev, b, e);
    if (t->he2el && he != NIL) t->he2el[he] = e;
    return e;
}

static void gate_kill(trav *t, uint32_t e)
{
    t->alive[e] = 0;
    vlist_del(t->ohead, t->onext, t->oprev, t->from[e], e);
    vlist_del(t->ihead, t->inext, t->iprev, t->to[e], e);
}

static void link2(trav *t, uint32_t a, uint32_t b)
{
    t->next[a] = b;
    t->prev[b] = a;
}

static int trav_init(srs_ctx *ctx, trav *t, const srs_basemesh *m, uint32_t nv, uint32_t nf)
{
    memset(t, 0, sizeof *t);
    t->cap = 3 * nf;
    t->m = m;
    uint32_t **arr[] = {&t->from, &t->to, &t->next, &t->prev, &t->onext,
                        &t->oprev, &t->inext, &t->iprev, &t->he, &t->stack};
    int ok = 1;
    for (size_t i = 0; i < sizeof arr / sizeof arr[0]; i++)
        ok &= (*arr[i] = srs_malloc(ctx, (size_t)t->cap * sizeof(uint32_t))) != NULL;
    t->alive = srs_malloc(ctx, t->cap);
    t->ohead = srs_malloc(ctx, (size_t)nv * sizeof(uint32_t));
    t->ihead = srs_malloc(ctx, (size_t)nv * sizeof(uint32_t));
    ok &= t->alive && t->ohead && t->ihead;
    if (m) {
        t->he2el = srs_malloc(ctx, (size_t)t->cap * sizeof(uint32_t));
        t->fdone = srs_calloc(ctx, nf, 1);
        t->vnew = srs_malloc(ctx, (size_t)nv * sizeof(uint32_t));
        ok &= t->he2el && t->fdone && t->vnew;
        if (ok) memset(t->vnew, 0xff, (size_t)nv * sizeof(uint32_t));
    }
    if (!ok) return srs_fail(ctx, SRS_E_NOMEM, "out of memory coding the base connectivity");
    memset(t->ohead, 0xff, (size_t)nv * sizeof(uint32_t));
    memset(t->ihead, 0xff, (size_t)nv * sizeof(uint32_t));
    srs_rc_models_init(&t->sym[0][0], sizeof t->sym / sizeof(srs_rc_model));
    srs_rc_models_init(&t->kind, 1);
    srs_rc_models_init(t->dist, SRS_BIO_EG);
    srs_rc_models_init(t->occ, SRS_BIO_EG);
    return SRS_OK;
}

static void trav_free(srs_ctx *ctx, trav *t)
{
    void *arr[] = {t->from, t->to, t->next, t->prev, t->onext, t->oprev, t->inext, t->iprev,
                   t->he, t->stack, t->alive, t->ohead, t->ihead, t->he2el, t->fdone, t->vnew};
    for (size_t i = 0; i < sizeof arr / sizeof arr[0]; i++) srs_free(ctx, arr[i]);
}

/* Symbols as a chain of binary decisions (C first: the commonest), in the
 * context of the previous symbol. */
static int code_sym(srs_bio *b, srs_rc_model *m, int s)
{
    for (int i = 0; i < NSYM - 1; i++)
        if (srs_bio_bit(b, &m[i], s == i)) return i;
    return SYM_B;
}

static int glued(const trav *t, uint32_t h)
{
    uint32_t o = t->m->he_opp[h];
    return o != NIL && t->fdone[o / 3];
}

/*
 * Encoder: the border gate at which the new face across o (its half-edges
 * hac = a->c and hcb = c->b) meets the region at c. Turning from the face
 * around c counter-clockwise, the first met face holds the gate leaving c
 * (kind 0); if the mesh boundary comes first, turning clockwise, the first
 * met face holds the gate entering c (kind 1).
 */
static uint32_t find_ref(const trav *t, uint32_t hcb, int *kind)
{
    const srs_basemesh *m = t->m;
    uint32_t h = hcb;
    for (uint32_t guard = 0; guard < 3 * m->nf; guard++) {
        uint32_t q = m->he_opp[srs_he_prev(h)];
        if (q == NIL) break;
        if (t->fdone[q / 3]) { *kind = 0; return t->he2el[q]; }
        h = q;
    }
    h = hcb;
    for (uint32_t guard = 0; guard < 3 * m->nf; guard++) {
        uint32_t q = m->he_opp[h];
        if (q == NIL) break;
        if (t->fdone[q / 3]) { *kind = 1; return t->he2el[q]; }
        h = srs_he_next(q);
    }
    return NIL;
}

static uint32_t list_pos(const uint32_t *head, const uint32_t *nx, uint32_t v, uint32_t e)
{
    uint32_t k = 0;
    for (uint32_t x = head[v]; x != NIL && x != e; x = nx[x]) k++;
    return k;
}

static uint32_t list_at(const uint32_t *head, const uint32_t *nx, uint32_t v, uint64_t k)
{
    uint32_t x = head[v];
    while (x != NIL && k--) x = nx[x];
    return x;
}

#define INTERNAL(ctx) srs_fail(ctx, SRS_E_GENERIC, "internal: base connectivity traversal out of step with the mesh")

int srs_basecode_conn(srs_ctx *ctx, srs_bio *b, const srs_basemesh *m, uint32_t nv, uint32_t nf,
                      uint32_t *fv, uint32_t *vmap, uint32_t *fmap, uint8_t *frot)
{
    const int enc = b->enc;
    trav t;
    int rc = trav_init(ctx, &t, enc ? m : NULL, nv, nf);
    uint32_t nverts = 0, nfaces = 0, scan = 0;
    int prev_sym = NSYM;
    while (!rc && !b->bad && nfaces < nf) {
        /* a new component: its first face, three new vertices */
        uint32_t f0 = 0;
        if (enc) {
            while (t.fdone[scan]) scan++;
            f0 = scan;
            for (int k = 0; k < 3; k++)
                if (t.vnew[m->fv[3 * f0 + k]] != NIL) rc = INTERNAL(ctx);
        }
        if (rc) break;
        if (nverts + 3 > nv || nverts + 3 < nverts) { b->bad = 1; break; }
        uint32_t g0 = NIL;
        for (uint32_t k = 0; k < 3; k++) {
            fv[3 * (size_t)nfaces + k] = nverts + k;
            if (enc) {
                vmap[nverts + k] = m->fv[3 * f0 + k];
                t.vnew[m->fv[3 * f0 + k]] = nverts + k;
            }
        }
        if (enc) fmap[nfaces] = f0, frot[nfaces] = 0, t.fdone[f0] = 1;
        uint32_t e[3];
        for (uint32_t k = 0; k < 3; k++) e[k] = gate_new(&t, nverts + k, nverts + (k + 1) % 3, enc ? 3 * f0 + k : NIL);
        link2(&t, e[0], e[1]), link2(&t, e[1], e[2]), link2(&t, e[2], e[0]);
        g0 = e[0];
        nverts += 3;
        nfaces++;
        t.sp = 0;
        for (uint32_t g = g0; g != NIL && !b->bad && !rc;) {
            uint32_t a = t.from[g], bb = t.to[g], pg = t.prev[g], ng = t.next[g];
            uint32_t o = NIL, hac = NIL, hcb = NIL, ref = NIL;
            int s = SYM_B, kind = 0;
            if (enc) {
                o = m->he_opp[t.he[g]];
                if (o != NIL) {
                    hac = srs_he_next(o), hcb = srs_he_prev(o);
                    uint32_t c_old = m->fv[hcb];
                    int gl = glued(&t, hac), gr = glued(&t, hcb);
                    if (t.fdone[o / 3]) rc = INTERNAL(ctx);
                    else if (t.vnew[c_old] == NIL) s = SYM_C, rc = gl || gr ? INTERNAL(ctx) : SRS_OK;
                    else if (gl && gr) {
                        s = SYM_E;
                        if (t.he2el[m->he_opp[hac]] != pg || t.he2el[m->he_opp[hcb]] != ng || t.prev[pg] != ng)
                            rc = INTERNAL(ctx);
                    } else if (gl) {
                        s = SYM_L;
                        if (t.he2el[m->he_opp[hac]] != pg) rc = INTERNAL(ctx);
                    } else if (gr) {
                        s = SYM_R;
                        if (t.he2el[m->he_opp[hcb]] != ng) rc = INTERNAL(ctx);
                    } else {
                        s = SYM_S;
                        ref = find_ref(&t, hcb, &kind);
                        if (ref == NIL || !t.alive[ref]) rc = INTERNAL(ctx);
                    }
                }
                if (rc) break;
            }
            s = code_sym(b, t.sym[prev_sym], s);
            prev_sym = s;
            if (b->bad) break;
            if (s != SYM_B && nfaces == nf) { b->bad = 1; break; }
            uint32_t c = NIL, next_g = NIL;
            switch (s) {
            case SYM_B:
                gate_kill(&t, g);
                if (ng != g) link2(&t, pg, ng), next_g = ng;
                break;
            case SYM_C: {
                if (nverts == nv) { b->bad = 1; break; }
                c = nverts++;
                if (enc) vmap[c] = m->fv[hcb], t.vnew[m->fv[hcb]] = c;
                uint32_t A = gate_new(&t, a, c, hac), Cb = gate_new(&t, c, bb, hcb);
                if (A == NIL || Cb == NIL) { b->bad = 1; break; }
                gate_kill(&t, g);
                if (ng == g) link2(&t, A, Cb), link2(&t, Cb, A);
                else link2(&t, pg, A), link2(&t, A, Cb), link2(&t, Cb, ng);
                next_g = Cb;
                break;
            }
            case SYM_L: {
                if (pg == g || t.to[pg] != a) { b->bad = 1; break; }
                c = t.from[pg];
                uint32_t ppg = t.prev[pg], Cb = gate_new(&t, c, bb, hcb);
                if (Cb == NIL) { b->bad = 1; break; }
                gate_kill(&t, g), gate_kill(&t, pg);
                if (ppg != g) link2(&t, ppg, Cb), link2(&t, Cb, ng);
                next_g = Cb;
                break;
            }
            case SYM_R: {
                if (ng == g || t.from[ng] != bb) { b->bad = 1; break; }
                c = t.to[ng];
                uint32_t nng = t.next[ng], A = gate_new(&t, a, c, hac);
                if (A == NIL) { b->bad = 1; break; }
                gate_kill(&t, g), gate_kill(&t, ng);
                if (nng != g) link2(&t, pg, A), link2(&t, A, nng);
                next_g = A;
                break;
            }
            case SYM_E:
                if (pg == g || ng == g || pg == ng || t.prev[pg] != ng || t.to[pg] != a || t.from[ng] != bb ||
                    t.from[pg] != t.to[ng]) {
                    b->bad = 1;
                    break;
                }
                c = t.from[pg];
                gate_kill(&t, g), gate_kill(&t, pg), gate_kill(&t, ng);
                break;
            case SYM_S: {
                /* the vertex by its distance back from the newest one, then
                 * which of its gates */
                kind = srs_bio_bit(b, &t.kind, kind);
                uint32_t cv = enc ? t.from[ref] : 0;
                if (enc && kind) cv = t.to[ref];
                uint64_t d = srs_bio_uint(b, t.dist, enc ? nverts - 1 - cv : 0);
                if (b->bad || d >= nverts) { b->bad = 1; break; }
                c = nverts - 1 - (uint32_t)d;
                uint32_t *head = kind ? t.ihead : t.ohead, *nx = kind ? t.inext : t.onext;
                uint64_t k = srs_bio_uint(b, t.occ, enc ? list_pos(head, nx, c, ref) : 0);
                uint32_t r = list_at(head, nx, c, k);
                if (b->bad || r == NIL) { b->bad = 1; break; }
                /* the face goes between the live gates pt and tt around c:
                 * the loops become (A, tt .. pg) and (Cb, ng .. pt); tt == g
                 * or pt == g when only boundary edges already met lie
                 * between c and a, or b and c: that loop is A, or Cb, alone */
                uint32_t tt = kind ? t.next[r] : r, pt = kind ? r : t.prev[r];
                if (r == g || c == a || c == bb) { b->bad = 1; break; }
                uint32_t A = gate_new(&t, a, c, hac), Cb = gate_new(&t, c, bb, hcb);
                if (A == NIL || Cb == NIL) { b->bad = 1; break; }
                gate_kill(&t, g);
                if (tt == g) link2(&t, pg, Cb), link2(&t, Cb, ng);
                else if (pt == g) link2(&t, pg, A), link2(&t, A, ng);
                else if (ng == g) link2(&t, Cb, A), link2(&t, A, tt), link2(&t, pt, Cb);
                else link2(&t, pg, A), link2(&t, A, tt), link2(&t, pt, Cb), link2(&t, Cb, ng);
                t.stack[t.sp++] = A;
                next_g = Cb;
                break;
            }
            }
            if (b->bad) break;
            if (s != SYM_B) {
                uint32_t *tri = fv + 3 * (size_t)nfaces;
                tri[0] = bb, tri[1] = a, tri[2] = c;
                if (enc) fmap[nfaces] = o / 3, frot[nfaces] = (uint8_t)(o % 3), t.fdone[o / 3] = 1;
                nfaces++;
            }
            while (next_g == NIL && t.sp > 0) {
                uint32_t x = t.stack[--t.sp];
                if (t.alive[x]) next_g = x;
            }
            g = next_g;
        }
    }
    if (!rc && !b->bad && nverts != nv) b->bad = 1;
    if (!rc && enc && b->bad) rc = INTERNAL(ctx);
    trav_free(ctx, &t);
    return rc;
}
