/* The corpus manifest: the test split recorded in CORPUS/manifest.json,
 * the rest of the file kept byte for byte, and errors on bad manifests. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gelos_json.h"
#include "gelos_manifest.h"
#include "testutil.h"

static void put(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

/* A manifest the way gelos ingest writes one: numbers of every kind,
 * nested arrays, a null, escapes and non-ASCII names. */
static void write_ingest_like(const char *path)
{
    FILE *f = fopen(path, "wb");
    gelos_json j;
    int i;
    gelos_json_init(&j, f, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "generator", "gelos 0.1.0");
    gelos_json_str(&j, "stage", "ingest");
    gelos_json_begin_array(&j, "takes");
    for (i = 0; i < 3; i++) {
        char name[32];
        snprintf(name, sizeof name, "s1_u%03d", i + 1);
        gelos_json_begin_object(&j, NULL);
        gelos_json_str(&j, "name", name);
        gelos_json_str(&j, "source", "/data/Prise \"é\"\\1.csv");
        gelos_json_null(&j, "audio");
        gelos_json_num(&j, "rate", 100);
        gelos_json_num(&j, "seconds", 15.06 + i);
        gelos_json_num(&j, "tiny", 1.5e-300);
        gelos_json_bool(&j, "head_pose", i != 1);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    CHECK(gelos_json_finish(&j) == GELOS_OK);
    fclose(f);
}

static void test_set_and_get(const char *dir)
{
    char path[600];
    char *test_names[] = {"s1_u002"}, *train_names[] = {"s1_u001", "s1_u003"};
    gelos_split sp = {0}, got;
    gelos_jvalue root;
    gelos_diag d;
    size_t n0, n1;
    char *before, *after;
    gelos_diag_init(&d);
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    write_ingest_like(path);
    before = tu_slurp(path, &n0);
    sp.seed = 9223372036854775809ULL; /* 2^63 + 1: not exact as a double */
    sp.stage = "segment";
    sp.drawn_from = "takes segmented as A-B-A or C-B-C";
    sp.test = test_names;
    sp.n_test = 1;
    sp.train = train_names;
    sp.n_train = 2;
    CHECK_OK(gelos_manifest_set_split(dir, &sp, &d), &d);
    CHECK_OK(gelos_manifest_get_split(dir, &got, &d), &d);
    CHECK(got.seed == sp.seed);
    CHECK(got.n_test == 1 && strcmp(got.test[0], "s1_u002") == 0);
    CHECK(got.n_train == 2 && strcmp(got.train[1], "s1_u003") == 0);
    CHECK(got.stage && strcmp(got.stage, "segment") == 0);
    gelos_split_free(&got);
    gelos_split_free(NULL);
    /* the rest is untouched: without the split it writes back to the very
     * bytes ingest wrote */
    CHECK_OK(gelos_jvalue_read_path(path, &root, &d), &d);
    CHECK(gelos_jvalue_remove(&root, "test_split") == 1);
    {
        char *mem = NULL;
        size_t mn = 0;
        FILE *f = open_memstream(&mem, &mn);
        gelos_json j;
        gelos_json_init(&j, f, 1);
        gelos_json_value(&j, NULL, &root);
        CHECK(gelos_json_finish(&j) == GELOS_OK);
        fclose(f);
        CHECK(before && mn == n0 && memcmp(mem, before, n0) == 0);
        free(mem);
    }
    gelos_jvalue_free(&root);
    /* a second split replaces the first, in place */
    sp.seed = 2;
    sp.n_test = 0;
    CHECK_OK(gelos_manifest_set_split(dir, &sp, &d), &d);
    after = tu_slurp(path, &n1);
    {
        const char *p = after;
        int count = 0;
        while (p && (p = strstr(p, "\"test_split\"")) != NULL) {
            count++;
            p++;
        }
        CHECK_MSG(count == 1, "%d test_split members", count);
    }
    CHECK_OK(gelos_manifest_get_split(dir, &got, &d), &d);
    CHECK(got.seed == 2 && got.n_test == 0 && got.n_train == 2);
    gelos_split_free(&got);
    free(before);
    free(after);
}

static void test_errors(const char *dir)
{
    char path[700], sub[600];
    gelos_split sp = {0}, got;
    gelos_diag d;
    char *names[] = {"a"};
    sp.stage = "segment";
    sp.test = names;
    sp.n_test = 1;
    snprintf(sub, sizeof sub, "%s/none", dir);
    mkdir(sub, 0777);
    snprintf(path, sizeof path, "%s/manifest.json", sub);
    remove(path); /* left by an earlier run */
    gelos_diag_init(&d);
    /* no manifest */
    CHECK(gelos_manifest_set_split(sub, &sp, &d) == GELOS_ERR_NOT_FOUND);
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_NOT_FOUND);
    /* a manifest without a split */
    snprintf(path, sizeof path, "%s/manifest.json", sub);
    put(path, "{\"stage\": \"ingest\"}\n");
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_NOT_FOUND);
    CHECK(strstr(d.message, "test_split") != NULL);
    /* not JSON: the error names the line, and the file is left as it was */
    put(path, "{\n  \"stage\": \"ingest\",\n  oops\n}\n");
    CHECK(gelos_manifest_set_split(sub, &sp, &d) == GELOS_ERR_FORMAT);
    CHECK_MSG(d.line == 3, "line %lu", d.line);
    {
        size_t n;
        char *b = tu_slurp(path, &n);
        CHECK(b && strcmp(b, "{\n  \"stage\": \"ingest\",\n  oops\n}\n") == 0);
        free(b);
    }
    /* not an object */
    put(path, "[1, 2]\n");
    CHECK(gelos_manifest_set_split(sub, &sp, &d) == GELOS_ERR_FORMAT);
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_FORMAT);
    /* a split of the wrong shape: the error names the line of the value */
    put(path, "{\n\"test_split\": {\n\"seed\": 1,\n\"test\": [\"a\", 3],\n\"train\": []\n}\n}\n");
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_FORMAT);
    CHECK_MSG(d.line == 4, "line %lu: %s", d.line, d.message);
    put(path, "{\"test_split\": {\"seed\": -1, \"test\": [], \"train\": []}}");
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_FORMAT);
    CHECK(strstr(d.message, "seed") != NULL);
    put(path, "{\"test_split\": {\"seed\": 1.5, \"test\": [], \"train\": []}}");
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_FORMAT);
    put(path, "{\"test_split\": {\"seed\": 1, \"test\": []}}");
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_FORMAT);
    CHECK(strstr(d.message, "train") != NULL);
    put(path, "{\"test_split\": [], \"x\": 1}");
    CHECK(gelos_manifest_get_split(sub, &got, &d) == GELOS_ERR_FORMAT);
}

int main(void)
{
    char dir[512];
    snprintf(dir, sizeof dir, "%s/manifest", GELOS_TEST_TMP);
    mkdir(GELOS_TEST_TMP, 0777);
    mkdir(dir, 0777);
    test_set_and_get(dir);
    test_errors(dir);
    return tu_finish("test_manifest");
}
