/* Praat TextGrid: golden long-format output, read back, Praat's short
 * format, UTF-8 BOM and UTF-16, comments, errors with line:column. */
#include <string.h>

#include "gelos_textgrid.h"
#include "testutil.h"

static const char golden[] = "File type = \"ooTextFile\"\n"
                             "Object class = \"TextGrid\"\n"
                             "\n"
                             "xmin = 0 \n"
                             "xmax = 2.5 \n"
                             "tiers? <exists> \n"
                             "size = 2 \n"
                             "item []: \n"
                             "    item [1]:\n"
                             "        class = \"IntervalTier\" \n"
                             "        name = \"face\" \n"
                             "        xmin = 0 \n"
                             "        xmax = 2.5 \n"
                             "        intervals: size = 3 \n"
                             "        intervals [1]:\n"
                             "            xmin = 0 \n"
                             "            xmax = 0.73 \n"
                             "            text = \"A\" \n"
                             "        intervals [2]:\n"
                             "            xmin = 0.73 \n"
                             "            xmax = 1.9 \n"
                             "            text = \"say \"\"hi\"\"\" \n"
                             "        intervals [3]:\n"
                             "            xmin = 1.9 \n"
                             "            xmax = 2.5 \n"
                             "            text = \"\" \n"
                             "    item [2]:\n"
                             "        class = \"TextTier\" \n"
                             "        name = \"marks\" \n"
                             "        xmin = 0 \n"
                             "        xmax = 2.5 \n"
                             "        points: size = 1 \n"
                             "        points [1]:\n"
                             "            number = 1.25 \n"
                             "            mark = \"ding\" \n";

static const char short_form[] = "File type = \"ooTextFile\"\n"
                                 "Object class = \"TextGrid\"\n"
                                 "\n"
                                 "0\n2.5\n<exists>\n2\n"
                                 "\"IntervalTier\"\n\"face\"\n0\n2.5\n3\n"
                                 "0\n0.73\n\"A\"\n0.73\n1.9\n\"say \"\"hi\"\"\"\n1.9\n2.5\n\"\"\n"
                                 "\"TextTier\"\n\"marks\"\n0\n2.5\n1\n1.25\n\"ding\"\n";

static void build(gelos_textgrid *tg)
{
    size_t a, b;
    gelos_textgrid_init(tg, 0, 2.5);
    CHECK(gelos_textgrid_add_tier(tg, "face", 0, &a) == GELOS_OK);
    CHECK(gelos_textgrid_add_tier(tg, "marks", 1, &b) == GELOS_OK);
    CHECK(gelos_textgrid_add_interval(tg, a, 0, 0.73, "A") == GELOS_OK);
    CHECK(gelos_textgrid_add_interval(tg, a, 0.73, 1.9, "say \"hi\"") == GELOS_OK);
    CHECK(gelos_textgrid_add_interval(tg, a, 1.5, 2.5, "gap") == GELOS_ERR_INVALID);
    CHECK(gelos_textgrid_add_interval(tg, a, 1.9, 2.5, NULL) == GELOS_OK);
    CHECK(gelos_textgrid_add_point(tg, b, 1.25, "ding") == GELOS_OK);
    CHECK(gelos_textgrid_add_interval(tg, b, 0, 1, "x") == GELOS_ERR_INVALID);
}

static void check_grid(const gelos_textgrid *tg)
{
    CHECK(tg->n_tiers == 2);
    if (tg->n_tiers != 2)
        return;
    CHECK(tg->xmin == 0 && tg->xmax == 2.5);
    CHECK(strcmp(tg->tiers[0].name, "face") == 0 && !tg->tiers[0].is_point);
    CHECK(tg->tiers[0].n == 3 && tg->tiers[0].items[1].xmin == 0.73);
    CHECK(strcmp(tg->tiers[0].items[1].text, "say \"hi\"") == 0);
    CHECK(strcmp(tg->tiers[0].items[2].text, "") == 0);
    CHECK(tg->tiers[1].is_point && tg->tiers[1].n == 1 && tg->tiers[1].items[0].xmin == 1.25);
    CHECK(strcmp(tg->tiers[1].items[0].text, "ding") == 0);
    CHECK(gelos_textgrid_find_tier(tg, "marks") == 1 && gelos_textgrid_find_tier(tg, "x") == -1);
}

static void test_golden(void)
{
    gelos_textgrid tg, back;
    gelos_diag d;
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    gelos_diag_init(&d);
    build(&tg);
    CHECK_OK(gelos_textgrid_write_file(f, &tg, &d), &d);
    fclose(f);
    CHECK_MSG(n == strlen(golden) && memcmp(buf, golden, n) == 0, "wrote:\n%s", buf);
    CHECK_OK(gelos_textgrid_read_mem(buf, n, "golden", &back, &d), &d);
    check_grid(&back);
    gelos_textgrid_free(&back);
    CHECK_OK(gelos_textgrid_read_mem(short_form, strlen(short_form), "short", &back, &d), &d);
    check_grid(&back);
    gelos_textgrid_free(&back);
    gelos_textgrid_free(&tg);
    free(buf);
}

static void test_encodings(void)
{
    gelos_textgrid tg;
    gelos_diag d;
    size_t n = strlen(golden), i;
    unsigned char *b8 = malloc(n + 3), *b16 = malloc(2 * n + 2);
    char *with_comment;
    gelos_diag_init(&d);
    b8[0] = 0xEF, b8[1] = 0xBB, b8[2] = 0xBF;
    memcpy(b8 + 3, golden, n);
    CHECK_OK(gelos_textgrid_read_mem(b8, n + 3, "bom", &tg, &d), &d);
    check_grid(&tg);
    gelos_textgrid_free(&tg);
    /* UTF-16 BE with BOM, as Praat writes non-ASCII text; an e-acute label */
    b16[0] = 0xFE, b16[1] = 0xFF;
    for (i = 0; i < n; i++) {
        b16[2 + 2 * i] = 0;
        b16[3 + 2 * i] = (unsigned char)golden[i];
    }
    for (i = 0; i + 1 < n; i++)
        if (golden[i] == '"' && golden[i + 1] == 'A' && golden[i + 2] == '"')
            b16[3 + 2 * (i + 1)] = 0xE9;
    CHECK_OK(gelos_textgrid_read_mem(b16, 2 * n + 2, "utf16", &tg, &d), &d);
    CHECK(tg.n_tiers == 2 && strcmp(tg.tiers[0].items[0].text, "\xC3\xA9") == 0);
    gelos_textgrid_free(&tg);
    /* UTF-16 LE */
    b16[0] = 0xFF, b16[1] = 0xFE;
    for (i = 0; i < n; i++) {
        unsigned char t = b16[2 + 2 * i];
        b16[2 + 2 * i] = b16[3 + 2 * i];
        b16[3 + 2 * i] = t;
    }
    CHECK_OK(gelos_textgrid_read_mem(b16, 2 * n + 2, "utf16le", &tg, &d), &d);
    CHECK(tg.n_tiers == 2 && strcmp(tg.tiers[0].items[0].text, "\xC3\xA9") == 0);
    gelos_textgrid_free(&tg);
    with_comment = gelos_asprintf("! made by hand\n%s", short_form);
    CHECK_OK(gelos_textgrid_read_mem(with_comment, strlen(with_comment), "comment", &tg, &d), &d);
    check_grid(&tg);
    gelos_textgrid_free(&tg);
    gelos_free(with_comment);
    free(b8);
    free(b16);
}

static void test_errors(void)
{
    gelos_textgrid tg;
    gelos_diag d;
    char *bad;
    gelos_diag_init(&d);
    /* a number where the face tier's second interval text should be */
    bad = gelos_strdup(short_form);
    {
        char *p = strstr(bad, "\"say");
        memcpy(p, "   7", 4);
    }
    CHECK(gelos_textgrid_read_mem(bad, strlen(bad), "bad", &tg, &d) == GELOS_ERR_FORMAT);
    CHECK_MSG(d.line == 18 && d.column == 4, "line %lu col %lu", d.line, d.column);
    CHECK(strstr(d.message, "interval's text") != NULL);
    CHECK(tg.n_tiers == 0 && tg.tiers == NULL);
    gelos_free(bad);
    CHECK(gelos_textgrid_read_mem(short_form, 59, "cut", &tg, &d) == GELOS_ERR_TRUNCATED);
    CHECK(gelos_textgrid_read_mem("ooBinaryFile\x08TextGrid", 21, "bin", &tg, &d) ==
          GELOS_ERR_UNSUPPORTED);
    bad = gelos_strdup(short_form);
    {
        char *p = strstr(bad, "1.9\n2.5");
        p[2] = '8'; /* a gap between intervals 2 and 3 */
    }
    CHECK(gelos_textgrid_read_mem(bad, strlen(bad), "gap", &tg, &d) == GELOS_ERR_FORMAT);
    CHECK(strstr(d.message, "interval 3") != NULL);
    gelos_free(bad);
    CHECK(gelos_textgrid_read_mem("File type = \"ooTextFile\"\nObject class = \"Sound\"\n", 48,
                                  "sound", &tg, &d) == GELOS_ERR_FORMAT);
}

int main(void)
{
    test_golden();
    test_encodings();
    test_errors();
    return tu_finish("test_textgrid");
}
