/* io/json.c: the writer's output checked byte for byte and parsed back by
 * Python's json module when python3 is available; the reader against
 * tables of accepted and rejected documents (each rejection with its line
 * and column), round trips through the writer, trees built by hand, and
 * every allocation failing in turn. tests/json_python_check.py compares the
 * reader with Python's json module on random documents. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_json.h"
#include "testutil.h"

static void test_writer(void)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    gelos_json j;
    gelos_json_init(&j, f, 0);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "s", "a\"b\\c\n\x01");
    gelos_json_num(&j, "x", 0.1);
    gelos_json_int(&j, "n", -3);
    gelos_json_num(&j, "nan", NAN);
    gelos_json_num(&j, "whole", 42.0);
    gelos_json_bool(&j, "t", 1);
    gelos_json_null(&j, "z");
    gelos_json_begin_array(&j, "a");
    gelos_json_int(&j, NULL, 1);
    gelos_json_begin_object(&j, NULL);
    gelos_json_end_object(&j);
    gelos_json_begin_array(&j, NULL);
    gelos_json_end_array(&j);
    gelos_json_end_array(&j);
    gelos_json_end_object(&j);
    CHECK(gelos_json_finish(&j) == GELOS_OK);
    fclose(f);
    CHECK_MSG(strcmp(buf, "{\"s\":\"a\\\"b\\\\c\\n\\u0001\",\"x\":0.10000000000000001,\"n\":-3,"
                          "\"nan\":null,\"whole\":42,\"t\":true,\"z\":null,\"a\":[1,{},[]]}") == 0,
              "got %s", buf);
    free(buf);

    /* unbalanced nesting is reported */
    f = open_memstream(&buf, &len);
    gelos_json_init(&j, f, 1);
    gelos_json_begin_object(&j, NULL);
    CHECK(gelos_json_finish(&j) == GELOS_ERR_INVALID);
    fclose(f);
    free(buf);

    /* pretty output parses in an independent reader */
    {
        char path[512], cmd[1024];
        snprintf(path, sizeof path, "%s/json_test.json", GELOS_TEST_TMP);
        f = fopen(path, "wb");
        gelos_json_init(&j, f, 1);
        gelos_json_begin_object(&j, NULL);
        gelos_json_begin_array(&j, "takes");
        for (int i = 0; i < 3; i++) {
            gelos_json_begin_object(&j, NULL);
            gelos_json_int(&j, "i", i);
            gelos_json_str(&j, "name", "s\xc3\xa9");
            gelos_json_end_object(&j);
        }
        gelos_json_end_array(&j);
        gelos_json_end_object(&j);
        CHECK(gelos_json_finish(&j) == GELOS_OK);
        fclose(f);
        if (system("python3 -c 'import json' 2>/dev/null") == 0) {
            snprintf(
                cmd, sizeof cmd,
                "python3 -c 'import json,sys; d=json.load(open(sys.argv[1],encoding=\"utf-8\")); "
                "sys.exit(0 if [t[\"i\"] for t in d[\"takes\"]]==[0,1,2] and "
                "d[\"takes\"][0][\"name\"]==\"s\\u00e9\" else 1)' %s",
                path);
            CHECK(system(cmd) == 0);
        } else {
            fprintf(stderr, "python3 not available: the independent JSON parse was skipped\n");
        }
    }
}

/* ---- helpers ----------------------------------------------------------------- */

typedef struct membuf {
    char *p;
    size_t n;
} membuf;

/* The tree written through gelos_json_value; NULL when finish failed. */
static char *write_tree(const gelos_jvalue *v, int pretty)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    gelos_json j;
    gelos_status st;
    if (!f)
        return NULL;
    gelos_json_init(&j, f, pretty);
    gelos_json_value(&j, NULL, v);
    st = gelos_json_finish(&j);
    fclose(f);
    if (st != GELOS_OK) {
        free(buf);
        return NULL;
    }
    return buf;
}

/* Byte offset of line:col in s (lines at LF, line 1 after a BOM). */
static long long offset_of(const char *s, size_t n, unsigned long line, unsigned long col)
{
    size_t i = 0;
    unsigned long l = 1;
    if (n >= 3 && memcmp(s, "\xef\xbb\xbf", 3) == 0)
        i = 3;
    for (; i < n && l < line; i++)
        if (s[i] == '\n')
            l++;
    return (long long)(i + col - 1);
}

/* ---- accepted documents --------------------------------------------------------- */

typedef struct accept_case {
    const char *in;
    size_t in_len;   /* 0: strlen(in) */
    const char *out; /* written back compact */
} accept_case;

static const accept_case accepted[] = {
    {"null", 0, "null"},
    {"true", 0, "true"},
    {"false", 0, "false"},
    {" \t\r\n 0 \n", 0, "0"},
    {"-0", 0, "-0"},
    {"[]", 0, "[]"},
    {"{}", 0, "{}"},
    {"[ ]", 0, "[]"},
    {"{ \r\n }", 0, "{}"},
    {"\"\"", 0, "\"\""},
    {"[1,2.5,-3e2,4E+1,5e-1,0.0,-0.0,10]", 0, "[1,2.5,-3e2,4E+1,5e-1,0.0,-0.0,10]"},
    {"{ \"a\" : [ 1 , 2 ] ,\n\t\"b\":{\"c\":[true,false,null]}}", 0,
     "{\"a\":[1,2],\"b\":{\"c\":[true,false,null]}}"},
    {"[[[]],{},[{}],{\"\":[]}]", 0, "[[[]],{},[{}],{\"\":[]}]"},
    /* every escape; the writer names \" \\ \n \r \t and writes the rest as \u00XX */
    {"\"\\\"\\\\\\/\\b\\f\\n\\r\\t\"", 0, "\"\\\"\\\\/\\u0008\\u000c\\n\\r\\t\""},
    {"\"\\u0041\\u00e9\\u00E9\\u20AC\\u20ac\\u0001\\u001F\\u007f\"", 0,
     "\"A\xc3\xa9\xc3\xa9\xe2\x82\xac\xe2\x82\xac\\u0001\\u001f\x7f\""},
    /* surrogate pairs: U+1F600, U+10000, U+10FFFF */
    {"\"\\uD83D\\uDE00\\ud800\\udc00\\uDBFF\\uDFFF\"", 0,
     "\"\xf0\x9f\x98\x80\xf0\x90\x80\x80\xf4\x8f\xbf\xbf\""},
    /* raw UTF-8 of every length, at the edges of each range */
    {"\"\x7f\xc2\x80\xdf\xbf\xe0\xa0\x80\xed\x9f\xbf\xee\x80\x80\xef\xbf\xbf\xf0\x90\x80\x80"
     "\xf4\x8f\xbf\xbf\"",
     0,
     "\"\x7f\xc2\x80\xdf\xbf\xe0\xa0\x80\xed\x9f\xbf\xee\x80\x80\xef\xbf\xbf\xf0\x90\x80\x80"
     "\xf4\x8f\xbf\xbf\""},
    {"\"a\\u0000b\"", 0, "\"a\\u0000b\""},
    {"\xef\xbb\xbf{\"k\":1}", 0, "{\"k\":1}"},
    {"\xef\xbb\xbf 7 ", 0, "7"},
    {"{\"\xc3\xa9t\xc3\xa9\":\"\xf0\x9f\x98\x80\",\"k\\n\\\"\":1}", 0,
     "{\"\xc3\xa9t\xc3\xa9\":\"\xf0\x9f\x98\x80\",\"k\\n\\\"\":1}"},
    {"1.7976931348623157e308", 0, "1.7976931348623157e308"},
    {"-1.7976931348623157E+308", 0, "-1.7976931348623157E+308"},
    {"4.9e-324", 0, "4.9e-324"},
    {"1e-400", 0, "1e-400"},
    {"123456789012345678901234567890", 0, "123456789012345678901234567890"},
    {"-0.000000000000000000000000000001e-10", 0, "-0.000000000000000000000000000001e-10"},
    {"\"a/b\"", 0, "\"a/b\""},
    {"[\"\\u0000\"]", 0, "[\"\\u0000\"]"},
};

static void test_accept(void)
{
    size_t i;
    for (i = 0; i < sizeof accepted / sizeof accepted[0]; i++) {
        const accept_case *c = &accepted[i];
        size_t n = c->in_len ? c->in_len : strlen(c->in);
        gelos_jvalue v;
        gelos_diag d;
        char *out;
        gelos_diag_init(&d);
        CHECK_OK(gelos_jvalue_read_mem(c->in, n, "accept.json", &v, &d), &d);
        out = write_tree(&v, 0);
        CHECK_MSG(out && strcmp(out, c->out) == 0, "case %zu: %s gave %s, expected %s", i, c->in,
                  out ? out : "(write failed)", c->out);
        free(out);
        gelos_jvalue_free(&v);
        CHECK(v.type == GELOS_JSON_NULL && v.items == NULL && v.text == NULL);
    }
}

/* Values, positions and types of what was read. */
static void test_values(void)
{
    gelos_jvalue v;
    gelos_diag d;
    const gelos_jvalue *x;
    const char *doc = "{\n  \"n\": -0,\n  \"s\": \"a\\u0000b\",\n  \"tiny\": 1e-400,\n"
                      "  \"sub\": 4.9e-324,\n  \"big\": 1.7976931348623157e308,\n"
                      "  \"a\": [0.1, 1E2, -5]\n}\n";
    gelos_diag_init(&d);
    CHECK_OK(gelos_jvalue_read_mem(doc, strlen(doc), "values.json", &v, &d), &d);
    CHECK(v.type == GELOS_JSON_OBJECT && v.n == 6 && v.line == 1 && v.column == 1);
    x = gelos_jvalue_get(&v, "n");
    CHECK(x && x->type == GELOS_JSON_NUMBER && x->num == 0 && signbit(x->num) &&
          strcmp(x->text, "-0") == 0 && x->line == 2 && x->column == 8);
    x = gelos_jvalue_get(&v, "s");
    CHECK(x && x->type == GELOS_JSON_STRING && x->len == 3 && memcmp(x->text, "a\0b", 4) == 0);
    x = gelos_jvalue_get(&v, "tiny");
    CHECK(x && x->num == 0 && !signbit(x->num));
    x = gelos_jvalue_get(&v, "sub");
    CHECK(x && x->num > 0 && x->num < 1e-323);
    x = gelos_jvalue_get(&v, "big");
    CHECK(x && x->num == 1.7976931348623157e308);
    x = gelos_jvalue_get(&v, "a");
    CHECK(x && x->type == GELOS_JSON_ARRAY && x->n == 3 && x->line == 7 && x->column == 8);
    if (x && x->n == 3) {
        CHECK(x->items[0].num == 0.1 && x->items[1].num == 100 && x->items[2].num == -5);
        CHECK(x->items[2].line == 7 && x->items[2].column == 19);
    }
    CHECK(gelos_jvalue_get(&v, "missing") == NULL);
    CHECK(gelos_jvalue_get(x, "a") == NULL); /* an array has no members by name */
    CHECK(gelos_jvalue_get(NULL, "a") == NULL);
    CHECK(strcmp(v.keys[0], "n") == 0 && strcmp(v.keys[5], "a") == 0);
    gelos_jvalue_free(&v);
    gelos_jvalue_free(NULL);

    /* integers of 309 digits: 1e308 fits a double, 1e309 does not */
    {
        char digits[400];
        memset(digits, '0', sizeof digits);
        digits[0] = '1';
        digits[309] = '\0';
        CHECK_OK(gelos_jvalue_read_mem(digits, 309, "int.json", &v, &d), &d);
        CHECK(v.type == GELOS_JSON_NUMBER && v.num == 1e308 && strlen(v.text) == 309);
        gelos_jvalue_free(&v);
        digits[0] = '-';
        digits[1] = '1';
        digits[309] = '0';
        digits[311] = '\0';
        CHECK(gelos_jvalue_read_mem(digits, 311, "int.json", &v, &d) == GELOS_ERR_FORMAT);
        CHECK(d.column == 1 && strstr(d.message, "number out of range: -100000") != NULL &&
              strstr(d.message, "...") != NULL);
        /* and many digits that still round to a double */
        memset(digits, '9', sizeof digits);
        memcpy(digits, "0.", 2);
        CHECK_OK(gelos_jvalue_read_mem(digits, sizeof digits, "frac.json", &v, &d), &d);
        CHECK(v.num == 1.0 && v.text[sizeof digits - 1] == '9');
        gelos_jvalue_free(&v);
    }
}

/* ---- rejected documents --------------------------------------------------------- */

typedef struct reject_case {
    const char *in;
    size_t in_len; /* 0: strlen(in) */
    unsigned long line, col;
    const char *msg; /* a part of the message */
} reject_case;

static const reject_case rejected[] = {
    {"", 0, 1, 1,
     "expected a value (an object, array, string, number, true, false or null), "
     "found the end of the input"},
    {"   ", 0, 1, 4, "found the end of the input"},
    {"\n\n", 0, 3, 1, "expected a value"},
    {"[1,]", 0, 1, 4, "expected a value after ',' in the array opened at 1:1, found ']'"},
    {"{\"a\":1,}", 0, 1, 8,
     "expected a string key after ',' in the object opened at 1:1, found '}'"},
    {"{\"a\" 1}", 0, 1, 6,
     "expected ':' after the key \"a\" in the object opened at 1:1, found '1'"},
    {"{\"a\":1 x}", 0, 1, 8,
     "expected ',' or '}' after a member of the object opened at 1:1, "
     "found 'x'"},
    {"[\n  {\n    \"a\": 1\n    x\n  }\n]", 0, 4, 5,
     "expected ',' or '}' after a member of the object opened at 2:3, found 'x'"},
    {"[1 2]", 0, 1, 4,
     "expected ',' or ']' after an element of the array opened at 1:1, found '2'"},
    {"{1:2}", 0, 1, 2, "expected a string key or '}' in the object opened at 1:1, found '1'"},
    {"{\"a\":}", 0, 1, 6, "expected a value"},
    {"[", 0, 1, 2, "expected a value"},
    {"{", 0, 1, 2, "expected a string key or '}'"},
    {"{\"a\"", 0, 1, 5, "expected ':' after the key \"a\""},
    {"{\"a\":1", 0, 1, 7, "expected ',' or '}'"},
    {"[1,", 0, 1, 4, "expected a value"},
    {"\r\n[\r\n1,\r\n]", 0, 4, 1, "expected a value after ','"},
    {"01", 0, 1, 2, "leading 0"},
    {"-01", 0, 1, 3, "leading 0"},
    {"-", 0, 1, 2, "expected a digit after '-', found the end of the input"},
    {"-a", 0, 1, 2, "expected a digit after '-', found 'a'"},
    {"[-]", 0, 1, 3, "expected a digit after '-', found ']'"},
    {"1.", 0, 1, 3, "expected a digit after the decimal point"},
    {"1.e5", 0, 1, 3, "expected a digit after the decimal point, found 'e5'"},
    {".5", 0, 1, 1, "found '.'"},
    {"+1", 0, 1, 1, "found '+'"},
    {"1e", 0, 1, 3, "expected a digit in the exponent"},
    {"1e+", 0, 1, 4, "expected a digit in the exponent"},
    {"1E+-2", 0, 1, 4, "expected a digit in the exponent, found '-'"},
    {"0x10", 0, 1, 2, "expected the end of the input after the value, found 'x10'"},
    {"1_000", 0, 1, 2, "found '_'"},
    {"1E400", 0, 1, 1, "number out of range: 1E400"},
    {"-1e400", 0, 1, 1, "number out of range"},
    {"[1, 1e999]", 0, 1, 5, "number out of range"},
    {"NaN", 0, 1, 1, "found 'NaN'"},
    {"[NaN]", 0, 1, 2, "found 'NaN'"},
    {"Infinity", 0, 1, 1, "found 'Infinity'"},
    {"-Infinity", 0, 1, 2, "expected a digit after '-', found 'Infinity'"},
    {"nul", 0, 1, 1, "found 'nul'"},
    {"True", 0, 1, 1, "found 'True'"},
    {"truex", 0, 1, 5, "expected the end of the input after the value, found 'x'"},
    {"nulll", 0, 1, 5, "found 'l'"},
    {"undefined", 0, 1, 1, "found 'undefined'"},
    {"'a'", 0, 1, 1, "found '''"},
    {"\"abc", 0, 1, 5,
     "expected '\"' to close the string opened at 1:1, found the end of the input"},
    {"[\"a\nb\"]", 0, 1, 4, "found the control character U+000A"},
    {"\"\t\"", 0, 1, 2, "in the string opened at 1:1, found the control character U+0009"},
    {"\"a\0b\"", 5, 1, 3, "found the control character U+0000"},
    {"\"\\x\"", 0, 1, 3,
     "expected an escape (\\\" \\\\ \\/ \\b \\f \\n \\r \\t or \\uXXXX) after '\\', "
     "found 'x'"},
    {"\"\\'\"", 0, 1, 3, "expected an escape"},
    {"\"\\U0041\"", 0, 1, 3, "expected an escape"},
    {"\"\\u12G4\"", 0, 1, 6, "expected 4 hex digits after \\u, found 'G4'"},
    {"\"\\u12\"", 0, 1, 6, "expected 4 hex digits after \\u, found '\"'"},
    {"\"\\u00e9\\", 0, 1, 9, "after '\\', found the end of the input"},
    {"\"\\uD800\"", 0, 1, 2,
     "expected a low surrogate (\\uDC00-\\uDFFF) after the high "
     "surrogate \\uD800, found '\"'"},
    {"\"\\uD800\\u0041\"", 0, 1, 2, "after the high surrogate \\uD800, found \\u0041"},
    {"\"\\uD800\\uD800\"", 0, 1, 2, "found \\uD800"},
    {"\"\\uDBFFx\"", 0, 1, 2, "found 'x'"},
    {"\"\\uD800\\u00\"", 0, 1, 12, "expected 4 hex digits"},
    {"\"\\uDC00\"", 0, 1, 2,
     "expected a high surrogate (\\uD800-\\uDBFF) before the low "
     "surrogate \\uDC00"},
    {"\"ab\\uDFFF\\uD800\"", 0, 1, 4, "before the low surrogate \\uDFFF"},
    {"\"\xc0\xaf\"", 0, 1, 2,
     "expected UTF-8 text in the string opened at 1:1, found the byte "
     "0xC0, which is not UTF-8"},
    {"\"\xc1\xbf\"", 0, 1, 2, "not UTF-8"},
    {"\"\xe0\x80\xaf\"", 0, 1, 2, "not UTF-8"},                /* overlong, 3 bytes */
    {"\"\xf0\x8f\xbf\xbf\"", 0, 1, 2, "not UTF-8"},            /* overlong, 4 bytes */
    {"\"\xed\xa0\x80\"", 0, 1, 2, "0xED, which is not UTF-8"}, /* U+D800 encoded */
    {"\"\xed\xbf\xbf\"", 0, 1, 2, "not UTF-8"},                /* U+DFFF encoded */
    {"\"\xf4\x90\x80\x80\"", 0, 1, 2, "not UTF-8"},            /* U+110000 */
    {"\"\xf5\x80\x80\x80\"", 0, 1, 2, "not UTF-8"},
    {"\"\xf8\x88\x80\x80\x80\"", 0, 1, 2, "not UTF-8"},
    {"\"ab\xe2\x82\"", 0, 1, 4, "0xE2, which is not UTF-8"}, /* cut short */
    {"\"\xe2\x82", 0, 1, 2, "not UTF-8"},
    {"\"\x80\"", 0, 1, 2, "0x80, which is not UTF-8"},
    {"\"\xc3\xa9\xff\"", 0, 1, 4, "0xFF"},
    {"\xc3\xa9", 0, 1, 1,
     "expected a value (an object, array, string, number, true, false or "
     "null), found '\xc3\xa9'"},
    {"\xff", 0, 1, 1, "found the byte 0xFF, which is not UTF-8"},
    {"{\"a\":1,\"a\":2}", 0, 1, 8, "duplicate key \"a\" in the object opened at 1:1"},
    {"{\"a\":1,\"b\":{\"a\":1,\"b\":2,\"b\":3}}", 0, 1, 25,
     "duplicate key \"b\" in the object "
     "opened at 1:12"},
    {"{\"\\u0061\":1,\"a\":2}", 0, 1, 13, "duplicate key \"a\""},
    {"{\"\":1,\"\":2}", 0, 1, 7, "duplicate key \"\""},
    {"{\"k\\u0000\":1}", 0, 1, 4, "expected a key without U+0000"},
    {"[1] 2", 0, 1, 5, "expected the end of the input after the value, found '2'"},
    {"{} {}", 0, 1, 4, "expected the end of the input after the value, found '{'"},
    {"[1]\n\n  ]", 0, 3, 3, "expected the end of the input after the value, found ']'"},
    {"1 \0", 3, 1, 3, "found the control character U+0000"},
    {"\0", 1, 1, 1, "found the control character U+0000"},
    {"// c\n1", 0, 1, 1, "found '/'"},
    {"[1,/*x*/2]", 0, 1, 4, "found '/'"},
    {"[\"a\"\f]", 0, 1, 5, "found the control character U+000C"},
    {"[1,\v2]", 0, 1, 4, "U+000B"},
    {"\xef\xbb\xbf", 0, 1, 1, "found the end of the input"},
    {"\xef\xbb\xbf  x", 0, 1, 3, "found 'x'"},
    {"\xef\xbb\xbf\xef\xbb\xbf{}", 0, 1, 1, "found '\xef\xbb\xbf'"},
    {"\xef\xbb", 0, 1, 1, "found the byte 0xEF, which is not UTF-8"},
    {"\xfe\xff\0[", 4, 1, 1, "found the byte 0xFE"},
    {" \xef\xbb\xbf{}", 0, 1, 2, "found '\xef\xbb\xbf'"},
};

static void test_reject(void)
{
    size_t i;
    for (i = 0; i < sizeof rejected / sizeof rejected[0]; i++) {
        const reject_case *c = &rejected[i];
        size_t n = c->in_len ? c->in_len : strlen(c->in);
        gelos_jvalue v;
        gelos_diag d;
        gelos_status st;
        char text[2048];
        gelos_diag_init(&d);
        memset(&v, 0x5a, sizeof v); /* overwritten whatever it held */
        st = gelos_jvalue_read_mem(c->in, n, "reject.json", &v, &d);
        gelos_diag_format(&d, text, sizeof text);
        CHECK_MSG(st == GELOS_ERR_FORMAT, "case %zu (%s): status %s", i, c->in,
                  gelos_status_str(st));
        CHECK_MSG(d.line == c->line && d.column == c->col,
                  "case %zu (%s): at %lu:%lu, expected %lu:%lu (%s)", i, c->in, d.line, d.column,
                  c->line, c->col, text);
        CHECK_MSG(d.offset == offset_of(c->in, n, c->line, c->col),
                  "case %zu (%s): offset %lld, expected %lld", i, c->in, d.offset,
                  offset_of(c->in, n, c->line, c->col));
        CHECK_MSG(strstr(d.message, c->msg) != NULL,
                  "case %zu (%s): message \"%s\", expected "
                  "it to hold \"%s\"",
                  i, c->in, d.message, c->msg);
        CHECK_MSG(strncmp(text, "reject.json:", 12) == 0, "case %zu: %s", i, text);
        CHECK(v.type == GELOS_JSON_NULL && v.items == NULL && v.text == NULL && v.keys == NULL);
    }
}

/* The example of the header's contract, whole, and offsets given by hand. */
static void test_reject_text(void)
{
    const char *doc = "{\n  \"takes\": [\n  {\n    \"name\": \"s1_u001\"\n    x\n  }\n  ]\n}\n";
    gelos_jvalue v;
    gelos_diag d;
    char text[2048];
    gelos_diag_init(&d);
    CHECK(gelos_jvalue_read_mem(doc, strlen(doc), "manifest.json", &v, &d) == GELOS_ERR_FORMAT);
    gelos_diag_format(&d, text, sizeof text);
    CHECK_MSG(strcmp(text, "manifest.json:5:5: expected ',' or '}' after a member of the "
                           "object opened at 3:3, found 'x'") == 0,
              "got %s", text);
    CHECK(d.offset == 45);
    CHECK(d.status == GELOS_ERR_FORMAT);

    gelos_diag_init(&d);
    CHECK(gelos_jvalue_read_mem("\xef\xbb\xbf[1,\n 2,,]", 12, "bom.json", &v, &d) ==
          GELOS_ERR_FORMAT);
    CHECK(d.line == 2 && d.column == 4 && d.offset == 10);

    /* a source read from the middle: offsets count from the start of the
     * source, columns from where reading began */
    {
        const char *s = "xxxx[1,]";
        gelos_src *src = NULL;
        gelos_diag_init(&d);
        CHECK_OK(gelos_src_open_mem(&src, s, strlen(s), "mid.json", &d), &d);
        CHECK(gelos_src_seek(src, 4) == GELOS_OK);
        CHECK(gelos_jvalue_read(src, &v, &d) == GELOS_ERR_FORMAT);
        CHECK(d.line == 1 && d.column == 4 && d.offset == 7);
        gelos_src_close(src);
    }
}

/* ---- nesting ---------------------------------------------------------------------- */

static char *nested(int depth, int objects)
{
    char *s = malloc((size_t)depth * 6 + 8), *p = s;
    int i;
    for (i = 0; i < depth; i++) {
        if (objects && i % 2) {
            memcpy(p, "{\"k\":", 5);
            p += 5;
        } else {
            *p++ = '[';
        }
    }
    *p++ = '1';
    for (i = depth - 1; i >= 0; i--)
        *p++ = objects && i % 2 ? '}' : ']';
    *p = '\0';
    return s;
}

static void test_depth(void)
{
    int objects;
    for (objects = 0; objects < 2; objects++) {
        char *ok = nested(GELOS_JSON_MAX_DEPTH - 1, objects);
        char *deep = nested(GELOS_JSON_MAX_DEPTH, objects);
        char *out;
        gelos_jvalue v;
        gelos_diag d;
        size_t k;
        const char *q;
        gelos_diag_init(&d);
        CHECK_OK(gelos_jvalue_read_mem(ok, strlen(ok), "deep.json", &v, &d), &d);
        out = write_tree(&v, 0);
        CHECK_MSG(out && strcmp(out, ok) == 0, "depth %d written back as %s",
                  GELOS_JSON_MAX_DEPTH - 1, out ? out : "(failed)");
        free(out);
        out = write_tree(&v, 1);
        CHECK(out != NULL);
        free(out);
        gelos_jvalue_free(&v);

        CHECK(gelos_jvalue_read_mem(deep, strlen(deep), "deep.json", &v, &d) == GELOS_ERR_FORMAT);
        /* the column of the 32nd opening bracket */
        for (q = deep, k = 0; *q; q++)
            if ((*q == '[' || *q == '{') && ++k == GELOS_JSON_MAX_DEPTH)
                break;
        CHECK_MSG(d.line == 1 && d.column == (unsigned long)(q - deep) + 1,
                  "too deep reported at %lu:%lu: %s", d.line, d.column, d.message);
        CHECK(strstr(d.message, "expected at most 31 nested arrays and objects") != NULL);
        CHECK(v.type == GELOS_JSON_NULL);
        free(ok);
        free(deep);
    }
    /* far too deep: refused at the 32nd level without descending further */
    {
        size_t n = 100000, i;
        char *s = malloc(n);
        gelos_jvalue v;
        gelos_diag d;
        for (i = 0; i < n; i++)
            s[i] = '[';
        gelos_diag_init(&d);
        CHECK(gelos_jvalue_read_mem(s, n, "deep.json", &v, &d) == GELOS_ERR_FORMAT);
        CHECK(d.column == 32);
        free(s);
    }
}

/* ---- large containers -------------------------------------------------------------- */

static void test_large(void)
{
    size_t cap = 1 << 20, n = 0, i;
    char *s = malloc(cap), *out;
    gelos_jvalue v;
    gelos_diag d;
    const gelos_jvalue *x;
    char key[32];
    n += (size_t)sprintf(s + n, "{");
    for (i = 0; i < 3000; i++)
        n += (size_t)sprintf(s + n, "%s\"key%zu\":[%zu,\"%zu\"]", i ? "," : "", i, i, i * 7);
    n += (size_t)sprintf(s + n, "}");
    gelos_diag_init(&d);
    CHECK_OK(gelos_jvalue_read_mem(s, n, "large.json", &v, &d), &d);
    CHECK(v.n == 3000);
    x = gelos_jvalue_get(&v, "key2999");
    CHECK(x && x->n == 2 && strcmp(x->items[1].text, "20993") == 0);
    out = write_tree(&v, 0);
    CHECK(out && strcmp(out, s) == 0);
    free(out);
    gelos_jvalue_free(&v);

    /* the same with one key repeated at the end: found through the hash table */
    n--;
    n += (size_t)sprintf(s + n, ",\"key1234\":0}");
    CHECK(gelos_jvalue_read_mem(s, n, "large.json", &v, &d) == GELOS_ERR_FORMAT);
    CHECK(strstr(d.message, "duplicate key \"key1234\"") != NULL);
    CHECK(d.line == 1 && d.column == (unsigned long)(n - strlen("\"key1234\":0}")) + 1);

    /* a long string with escapes throughout */
    n = 0;
    s[n++] = '"';
    for (i = 0; i < 5000; i++)
        n += (size_t)sprintf(s + n, "ab\\n\\u00e9\\uD83D\\uDE00");
    s[n++] = '"';
    CHECK_OK(gelos_jvalue_read_mem(s, n, "long.json", &v, &d), &d);
    CHECK(v.type == GELOS_JSON_STRING && v.len == 5000 * (2 + 1 + 2 + 4));
    gelos_jvalue_free(&v);

    /* long keys in a diagnostic are cut */
    n = 0;
    n += (size_t)sprintf(s + n, "{\"");
    for (i = 0; i < 300; i++)
        n += (size_t)sprintf(s + n, "\xc3\xa9");
    n += (size_t)sprintf(s + n, "\" 1}");
    CHECK(gelos_jvalue_read_mem(s, n, "key.json", &v, &d) == GELOS_ERR_FORMAT);
    CHECK(strstr(d.message, "...\" in the object opened at 1:1") != NULL);
    snprintf(key, sizeof key, "%s", "\xc3\xa9\xc3\xa9");
    CHECK(strstr(d.message, key) != NULL);
    free(s);
}

/* ---- round trips through the writer ------------------------------------------------ */

static char *sample_document(int pretty)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    gelos_json j;
    int i;
    gelos_json_init(&j, f, pretty);
    gelos_json_begin_object(&j, NULL);
    gelos_json_str(&j, "name", "s1_u001");
    gelos_json_str(&j, "escapes",
                   "quote \" backslash \\ slash / nl \n cr \r tab \t bell \x07 "
                   "unit \x1f del \x7f");
    gelos_json_str(&j, "utf8", "\xc3\xa9t\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");
    gelos_json_str(&j, "none", NULL);
    gelos_json_num(&j, "tenth", 0.1);
    gelos_json_num(&j, "third", 1.0 / 3.0);
    gelos_json_num(&j, "big", 1e300);
    gelos_json_num(&j, "tiny", 4.9e-324);
    gelos_json_num(&j, "negzero", -0.0);
    gelos_json_num(&j, "whole", 120.0);
    gelos_json_num(&j, "large_whole", 1e17);
    gelos_json_num(&j, "nan", NAN);
    gelos_json_num(&j, "inf", -INFINITY);
    gelos_json_numf(&j, "short", 3.14159265, 4);
    gelos_json_int(&j, "min", INT64_MIN);
    gelos_json_int(&j, "max", INT64_MAX);
    gelos_json_bool(&j, "yes", 1);
    gelos_json_bool(&j, "no", 0);
    gelos_json_null(&j, "nothing");
    gelos_json_begin_object(&j, "empty_object");
    gelos_json_end_object(&j);
    gelos_json_begin_array(&j, "empty_array");
    gelos_json_end_array(&j);
    gelos_json_begin_array(&j, "takes");
    for (i = 0; i < 3; i++) {
        gelos_json_begin_object(&j, NULL);
        gelos_json_int(&j, "i", i);
        gelos_json_numf(&j, "rate", 100.0 + i / 3.0, 6);
        gelos_json_begin_array(&j, "markers");
        gelos_json_str(&j, NULL, "Face_LipUpper");
        gelos_json_begin_array(&j, NULL);
        gelos_json_num(&j, NULL, -1.5);
        gelos_json_begin_object(&j, NULL);
        gelos_json_end_object(&j);
        gelos_json_end_array(&j);
        gelos_json_end_array(&j);
        gelos_json_end_object(&j);
    }
    gelos_json_end_array(&j);
    gelos_json_str(&j, "", "empty key");
    gelos_json_end_object(&j);
    CHECK(gelos_json_finish(&j) == GELOS_OK);
    fclose(f);
    return buf;
}

static void test_roundtrip(void)
{
    int pretty;
    for (pretty = 0; pretty < 2; pretty++) {
        char *doc = sample_document(pretty), *back, *other;
        gelos_jvalue v;
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK_OK(gelos_jvalue_read_mem(doc, strlen(doc), "sample.json", &v, &d), &d);
        back = write_tree(&v, pretty);
        CHECK_MSG(back && strcmp(back, doc) == 0,
                  "pretty=%d: read and written back:\n%s\n"
                  "written first:\n%s",
                  pretty, back ? back : "(failed)", doc);
        CHECK(gelos_jvalue_get(&v, "none")->type == GELOS_JSON_NULL);
        CHECK(gelos_jvalue_get(&v, "nan")->type == GELOS_JSON_NULL);
        CHECK(gelos_jvalue_get(&v, "tenth")->num == 0.1);
        CHECK(gelos_jvalue_get(&v, "third")->num == 1.0 / 3.0);
        CHECK(gelos_jvalue_get(&v, "min")->num == -9223372036854775808.0);
        CHECK(strcmp(gelos_jvalue_get(&v, "utf8")->text,
                     "\xc3\xa9t\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80") == 0);
        /* and in the other layout: read that back to the same tree */
        other = write_tree(&v, !pretty);
        gelos_jvalue_free(&v);
        CHECK_OK(gelos_jvalue_read_mem(other, strlen(other), "other.json", &v, &d), &d);
        free(back);
        back = write_tree(&v, pretty);
        CHECK(back && strcmp(back, doc) == 0);
        gelos_jvalue_free(&v);
        free(back);
        free(other);
        free(doc);
    }
}

/* The path and FILE* doors, and a file that is not there. */
static void test_doors(void)
{
    char path[512];
    const char *doc = "{\"a\": [1, 2]}\n";
    gelos_jvalue v;
    gelos_diag d;
    gelos_src *src = NULL;
    FILE *f;
    snprintf(path, sizeof path, "%s/json_doors.json", GELOS_TEST_TMP);
    f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f)
        return;
    fputs(doc, f);
    fclose(f);
    gelos_diag_init(&d);
    CHECK_OK(gelos_jvalue_read_path(path, &v, &d), &d);
    CHECK(v.type == GELOS_JSON_OBJECT && v.n == 1 && v.items[0].n == 2);
    gelos_jvalue_free(&v);

    f = fopen(path, "rb");
    CHECK_OK(gelos_src_open_file(&src, f, "stream.json", &d), &d);
    CHECK_OK(gelos_jvalue_read(src, &v, &d), &d);
    CHECK(v.type == GELOS_JSON_OBJECT && v.items[0].items[1].num == 2);
    gelos_jvalue_free(&v);
    gelos_src_close(src);
    fclose(f);

    f = fopen(path, "wb");
    fputs("{\"a\": [1, 2]]\n", f);
    fclose(f);
    CHECK(gelos_jvalue_read_path(path, &v, &d) == GELOS_ERR_FORMAT);
    CHECK(strcmp(d.path, path) == 0 && d.line == 1 && d.column == 13);

    snprintf(path, sizeof path, "%s/json_doors_absent.json", GELOS_TEST_TMP);
    remove(path);
    CHECK(gelos_jvalue_read_path(path, &v, &d) == GELOS_ERR_NOT_FOUND);
    CHECK(v.type == GELOS_JSON_NULL);
}

/* ---- trees built by hand ------------------------------------------------------------ */

static void test_build(void)
{
    gelos_jvalue root, v, arr;
    char *out;
    size_t i;

    gelos_jvalue_init(&root, GELOS_JSON_OBJECT);
    CHECK(gelos_jvalue_string(&v, "s1_u001") == GELOS_OK);
    CHECK(gelos_jvalue_set(&root, "name", &v) == GELOS_OK);
    CHECK(v.type == GELOS_JSON_NULL && v.text == NULL);
    gelos_jvalue_number(&v, 0.1);
    CHECK(gelos_jvalue_set(&root, "x", &v) == GELOS_OK);
    gelos_jvalue_init(&arr, GELOS_JSON_ARRAY);
    gelos_jvalue_number(&v, 1);
    CHECK(gelos_jvalue_push(&arr, &v) == GELOS_OK);
    CHECK(gelos_jvalue_string(&v, "a\"b\n") == GELOS_OK);
    CHECK(gelos_jvalue_push(&arr, &v) == GELOS_OK);
    gelos_jvalue_init(&v, GELOS_JSON_TRUE);
    CHECK(gelos_jvalue_push(&arr, &v) == GELOS_OK);
    gelos_jvalue_init(&v, GELOS_JSON_NULL);
    CHECK(gelos_jvalue_push(&arr, &v) == GELOS_OK);
    gelos_jvalue_init(&v, GELOS_JSON_STRING); /* an empty string */
    CHECK(gelos_jvalue_push(&arr, &v) == GELOS_OK);
    CHECK(gelos_jvalue_set(&root, "list", &arr) == GELOS_OK);
    CHECK(arr.type == GELOS_JSON_NULL && arr.items == NULL);
    gelos_jvalue_number(&v, NAN);
    CHECK(gelos_jvalue_set(&root, "nan", &v) == GELOS_OK);
    gelos_jvalue_number(&v, -2.5e-8);
    CHECK(gelos_jvalue_set(&root, "small", &v) == GELOS_OK);
    /* replacing keeps the member's place */
    CHECK(gelos_jvalue_string(&v, "s2_u003") == GELOS_OK);
    CHECK(gelos_jvalue_set(&root, "name", &v) == GELOS_OK);
    gelos_jvalue_init(&v, GELOS_JSON_OBJECT);
    CHECK(gelos_jvalue_set(&root, "empty", &v) == GELOS_OK);
    gelos_jvalue_init(&v, GELOS_JSON_FALSE);
    CHECK(gelos_jvalue_set(gelos_jvalue_get_mut(&root, "empty"), "f", &v) == GELOS_OK);
    CHECK(gelos_jvalue_remove(&root, "x") == 1);
    CHECK(gelos_jvalue_remove(&root, "x") == 0);
    CHECK(gelos_jvalue_remove(&root, NULL) == 0);
    CHECK(gelos_jvalue_remove(NULL, "x") == 0);
    CHECK(root.n == 5);

    out = write_tree(&root, 0);
    CHECK_MSG(out && strcmp(out, "{\"name\":\"s2_u003\",\"list\":[1,\"a\\\"b\\n\",true,null,\"\"],"
                                 "\"nan\":null,\"small\":-2.4999999999999999e-08,"
                                 "\"empty\":{\"f\":false}}") == 0,
              "built tree written as %s", out ? out : "(failed)");
    free(out);
    out = write_tree(&root, 1);
    CHECK_MSG(out && strcmp(out, "{\n  \"name\": \"s2_u003\",\n  \"list\": [\n    1,\n"
                                 "    \"a\\\"b\\n\",\n    true,\n    null,\n    \"\"\n  ],\n"
                                 "  \"nan\": null,\n  \"small\": -2.4999999999999999e-08,\n"
                                 "  \"empty\": {\n    \"f\": false\n  }\n}\n") == 0,
              "built tree written as %s", out ? out : "(failed)");
    free(out);

    /* keyed inside an object being written by the streaming calls */
    {
        char *buf = NULL;
        size_t len = 0;
        FILE *f = open_memstream(&buf, &len);
        gelos_json j;
        gelos_json_init(&j, f, 0);
        gelos_json_begin_object(&j, NULL);
        gelos_json_value(&j, "tree", gelos_jvalue_get(&root, "empty"));
        gelos_json_value(&j, "none", NULL);
        gelos_json_end_object(&j);
        CHECK(gelos_json_finish(&j) == GELOS_OK);
        fclose(f);
        CHECK_MSG(strcmp(buf, "{\"tree\":{\"f\":false},\"none\":null}") == 0, "got %s", buf);
        free(buf);
    }

    /* wrong types: the value is released, the container untouched */
    CHECK(gelos_jvalue_string(&v, "lost") == GELOS_OK);
    CHECK(gelos_jvalue_push(&root, &v) == GELOS_ERR_INVALID);
    CHECK(v.type == GELOS_JSON_NULL && v.text == NULL);
    CHECK(gelos_jvalue_string(&v, "lost") == GELOS_OK);
    CHECK(gelos_jvalue_set(gelos_jvalue_get_mut(&root, "list"), "k", &v) == GELOS_ERR_INVALID);
    CHECK(v.type == GELOS_JSON_NULL);
    CHECK(gelos_jvalue_string(&v, "lost") == GELOS_OK);
    CHECK(gelos_jvalue_set(&root, NULL, &v) == GELOS_ERR_INVALID);
    CHECK(gelos_jvalue_push(NULL, NULL) == GELOS_ERR_INVALID);
    CHECK(gelos_jvalue_string(&v, NULL) == GELOS_ERR_INVALID && v.type == GELOS_JSON_NULL);
    CHECK(root.n == 5 && gelos_jvalue_get(&root, "list")->n == 5);
    gelos_jvalue_free(&root);
    CHECK(root.type == GELOS_JSON_NULL && root.n == 0);

    /* a tree read, changed and written back */
    {
        const char *doc = "{\"takes\":[\"a\",\"b\"],\"version\":1,\"rate\":1.50}";
        gelos_diag d;
        gelos_diag_init(&d);
        CHECK_OK(gelos_jvalue_read_mem(doc, strlen(doc), "m.json", &root, &d), &d);
        CHECK(gelos_jvalue_string(&v, "c") == GELOS_OK);
        CHECK(gelos_jvalue_push(gelos_jvalue_get_mut(&root, "takes"), &v) == GELOS_OK);
        gelos_jvalue_number(&v, 2);
        CHECK(gelos_jvalue_set(&root, "version", &v) == GELOS_OK);
        out = write_tree(&root, 0);
        CHECK_MSG(
            out && strcmp(out, "{\"takes\":[\"a\",\"b\",\"c\"],\"version\":2,\"rate\":1.50}") == 0,
            "got %s", out ? out : "(failed)");
        free(out);
        gelos_jvalue_free(&root);
    }

    /* deeper than the writer goes: finish reports it, nothing is lost */
    gelos_jvalue_init(&root, GELOS_JSON_ARRAY);
    for (i = 0; i < 40; i++) {
        gelos_jvalue outer;
        gelos_jvalue_init(&outer, GELOS_JSON_ARRAY);
        CHECK(gelos_jvalue_push(&outer, &root) == GELOS_OK);
        root = outer;
    }
    CHECK(write_tree(&root, 0) == NULL);
    gelos_jvalue_free(&root);
}

/* ---- allocation failures ------------------------------------------------------------ */

static struct {
    long calls, fail_at, live;
    int failed;
} g_al;

static void *al_malloc(size_t n, void *ud)
{
    void *p;
    (void)ud;
    if (++g_al.calls == g_al.fail_at) {
        g_al.failed = 1;
        return NULL;
    }
    p = malloc(n);
    if (p)
        g_al.live++;
    return p;
}

static void *al_realloc(void *p, size_t n, void *ud)
{
    (void)ud;
    if (++g_al.calls == g_al.fail_at) {
        g_al.failed = 1;
        return NULL;
    }
    return realloc(p, n);
}

static void al_free(void *p, void *ud)
{
    (void)ud;
    if (p)
        g_al.live--;
    free(p);
}

static void al_install(long fail_at)
{
    gelos_allocator a = {al_malloc, al_realloc, al_free, NULL};
    memset(&g_al, 0, sizeof g_al);
    g_al.fail_at = fail_at;
    gelos_set_allocator(&a);
}

/* Build a small tree with every building call; any status is accepted,
 * nothing may leak. */
static gelos_status build_under_failures(char **out)
{
    gelos_jvalue root, v, arr;
    gelos_status st = GELOS_OK, s;
    int i;
    char key[16];
    gelos_jvalue_init(&root, GELOS_JSON_OBJECT);
    gelos_jvalue_init(&arr, GELOS_JSON_ARRAY);
    for (i = 0; i < 12; i++) {
        snprintf(key, sizeof key, "k%d", i % 10);
        if ((s = gelos_jvalue_string(&v, key)) != GELOS_OK)
            st = s;
        else if ((s = gelos_jvalue_set(&root, key, &v)) != GELOS_OK)
            st = s;
        gelos_jvalue_number(&v, i);
        if ((s = gelos_jvalue_push(&arr, &v)) != GELOS_OK)
            st = s;
    }
    if ((s = gelos_jvalue_set(&root, "arr", &arr)) != GELOS_OK)
        st = s;
    gelos_jvalue_remove(&root, "k3");
    *out = st == GELOS_OK ? write_tree(&root, 0) : NULL;
    gelos_jvalue_free(&root);
    return st;
}

static void test_alloc_failures(void)
{
    char *doc = sample_document(1), *ref = NULL, *out;
    const char *extra = "{\"a\":1,\"b\":2,\"c\":3,\"d\":4,\"e\":5,\"f\":6,\"g\":7,\"h\":8,\"i\":9,"
                        "\"j\":[1,2,3,4,5,6,7,8,9],\"s\":\"0123456789012345678901234567890123456789"
                        "0123456789012345678901234567890123456789\\u00e9\"}";
    const char *inputs[2];
    long k;
    int which, wrong = 0, leaks = 0, done;
    inputs[0] = doc;
    inputs[1] = extra;
    for (which = 0; which < 2; which++) {
        done = 0;
        for (k = 1; k < 100000 && !done; k++) {
            gelos_jvalue v;
            gelos_diag d;
            gelos_status st;
            gelos_diag_init(&d);
            al_install(k);
            st = gelos_jvalue_read_mem(inputs[which], strlen(inputs[which]), "alloc.json", &v, &d);
            if (st == GELOS_OK) {
                done = !g_al.failed;
                gelos_jvalue_free(&v);
            } else if (st != GELOS_ERR_NOMEM || v.type != GELOS_JSON_NULL || v.items) {
                wrong++;
            }
            if (g_al.live != 0)
                leaks++;
            gelos_set_allocator(NULL);
        }
        CHECK_MSG(done, "input %d never read", which);
        CHECK_MSG(k > 10, "input %d: only %ld allocations", which, k);
    }
    CHECK_MSG(wrong == 0, "%d reads failed with something other than GELOS_ERR_NOMEM", wrong);
    CHECK_MSG(leaks == 0, "%d reads leaked", leaks);

    /* building: the same result whenever it succeeds, nothing left behind */
    CHECK(build_under_failures(&ref) == GELOS_OK && ref != NULL);
    done = 0;
    leaks = 0;
    wrong = 0;
    for (k = 1; k < 10000 && !done; k++) {
        gelos_status st;
        al_install(k);
        st = build_under_failures(&out);
        gelos_set_allocator(NULL);
        if (g_al.live != 0)
            leaks++;
        if (st == GELOS_OK && !g_al.failed) {
            done = 1;
            CHECK(out && ref && strcmp(out, ref) == 0);
        } else if (st != GELOS_ERR_NOMEM && !(st == GELOS_OK && g_al.failed)) {
            wrong++;
        }
        free(out);
    }
    CHECK(done);
    CHECK_MSG(leaks == 0, "%d builds leaked", leaks);
    CHECK_MSG(wrong == 0, "%d builds failed with something other than GELOS_ERR_NOMEM", wrong);
    free(ref);
    free(doc);
}

/* gelos_jvalue_write_mem gives what the writer writes to a stream. */
static void test_write_mem(void)
{
    static const char doc[] = "{\"a\": [1, 2.50, -0e3, \"x\\u00e9\"], \"b\": {\"c\": null}}";
    gelos_jvalue v;
    gelos_diag d;
    int pretty;
    gelos_diag_init(&d);
    CHECK_OK(gelos_jvalue_read_mem(doc, sizeof doc - 1, "m", &v, &d), &d);
    for (pretty = 0; pretty < 2; pretty++) {
        char *ref = write_tree(&v, pretty), *text = NULL;
        size_t n = 0;
        CHECK(gelos_jvalue_write_mem(&v, pretty, &text, &n) == GELOS_OK);
        CHECK(ref && text && n == strlen(ref) && strcmp(ref, text) == 0 && text[n] == 0);
        free(ref);
        gelos_free(text);
    }
    gelos_jvalue_free(&v);
}

int main(void)
{
    test_writer();
    test_write_mem();
    test_accept();
    test_values();
    test_reject();
    test_reject_text();
    test_depth();
    test_large();
    test_roundtrip();
    test_doors();
    test_build();
    test_alloc_failures();
    return tu_finish("test_json");
}
