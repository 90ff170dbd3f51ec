/* The face and head full-context label formats (io/gelos_fullctx.h). */
#include <stdio.h>
#include <string.h>

#include "gelos_fullctx.h"
#include "gelos_text.h"

const char *gelos_face_class_name(int cls)
{
    switch (cls) {
    case 0:
        return "A";
    case 1:
        return "B";
    case 2:
        return "C";
    }
    return "x";
}

int gelos_face_class_parse(const char *s, size_t n)
{
    if (n != 1)
        return -1;
    return s[0] == 'A' ? 0 : s[0] == 'B' ? 1 : s[0] == 'C' ? 2 : -1;
}

const char *gelos_head_ctx_name(int cls)
{
    return cls == 1 ? "osc" : cls == 0 ? "neutral" : "x";
}

int gelos_head_ctx_parse(const char *s, size_t n)
{
    if (n == 3 && memcmp(s, "osc", 3) == 0)
        return 1;
    if (n == 7 && memcmp(s, "neutral", 7) == 0)
        return 0;
    return -1;
}

size_t gelos_fullctx_face(int left, int c, int right, char *buf, size_t size)
{
    int n = snprintf(buf, size, "%s-%s+%s", gelos_face_class_name(left), gelos_face_class_name(c),
                     gelos_face_class_name(right));
    return n < 0 ? 0 : (size_t)n;
}

size_t gelos_fullctx_head(const int ctx[5], unsigned pos, unsigned count, char *buf, size_t size)
{
    char p[24], num[24];
    int n;
    if (ctx[2] == 1) {
        snprintf(p, sizeof p, "%u", pos);
        snprintf(num, sizeof num, "%u", gelos_fullctx_osc_group(count));
    } else {
        strcpy(p, "x");
        strcpy(num, "x");
    }
    n = snprintf(buf, size, "%s^%s-%s+%s=%s@%s_%s", gelos_head_ctx_name(ctx[0]),
                 gelos_head_ctx_name(ctx[1]), gelos_head_ctx_name(ctx[2]),
                 gelos_head_ctx_name(ctx[3]), gelos_head_ctx_name(ctx[4]), p, num);
    return n < 0 ? 0 : (size_t)n;
}

/* One context field [s, s + n): a unit, x (GELOS_CTX_NONE), or -2. */
static int ctx_field(const char *s, size_t n, int head)
{
    if (n == 1 && s[0] == 'x')
        return GELOS_CTX_NONE;
    {
        int c = head ? gelos_head_ctx_parse(s, n) : gelos_face_class_parse(s, n);
        return c < 0 ? -2 : c;
    }
}

gelos_status gelos_fullctx_face_parse(const char *label, int *left, int *c, int *right)
{
    const char *minus, *plus;
    if (!label || !(minus = strchr(label, '-')) || !(plus = strchr(minus + 1, '+')))
        return GELOS_ERR_FORMAT;
    *left = ctx_field(label, (size_t)(minus - label), 0);
    *c = ctx_field(minus + 1, (size_t)(plus - minus - 1), 0);
    *right = ctx_field(plus + 1, strlen(plus + 1), 0);
    if (*left == -2 || *c < 0 || *right == -2)
        return GELOS_ERR_FORMAT;
    return GELOS_OK;
}

gelos_status gelos_fullctx_head_parse(const char *label, gelos_fullctx_head_label *out)
{
    static const char seps[] = "^-+=@_";
    const char *at[7];
    size_t i;
    unsigned long v;
    if (!label)
        return GELOS_ERR_FORMAT;
    at[0] = label;
    for (i = 0; i < 6; i++) {
        const char *p = strchr(at[i], seps[i]);
        if (!p)
            return GELOS_ERR_FORMAT;
        at[i + 1] = p + 1;
    }
    for (i = 0; i < 5; i++) {
        out->ctx[i] = ctx_field(at[i], (size_t)(at[i + 1] - 1 - at[i]), 1);
        if (out->ctx[i] == -2)
            return GELOS_ERR_FORMAT;
    }
    if (out->ctx[2] == GELOS_CTX_NONE)
        return GELOS_ERR_FORMAT;
    if (out->ctx[2] == 0) {
        out->pos = out->count = 0;
        return strcmp(at[5], "x_x") == 0 && at[6] == at[5] + 2 ? GELOS_OK : GELOS_ERR_FORMAT;
    }
    if (gelos_span_to_ulong(gelos_span_make(at[5], (size_t)(at[6] - 1 - at[5])), &v, 1000000) ||
        v < 1)
        return GELOS_ERR_FORMAT;
    out->pos = (unsigned)v;
    if (gelos_span_to_ulong(gelos_span_cstr(at[6]), &v, 5) || v < 1)
        return GELOS_ERR_FORMAT;
    out->count = (unsigned)v;
    return GELOS_OK;
}
