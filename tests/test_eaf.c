/* ELAN EAF: golden output, read back, an ELAN-style file (unvalued
 * slots, reference annotations, entities, comments), errors. */
#include <string.h>

#include "gelos_eaf.h"
#include "testutil.h"

static const char golden[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<ANNOTATION_DOCUMENT AUTHOR=\"gelos\" DATE=\"1970-01-01T00:00:00+00:00\" FORMAT=\"3.0\" "
    "VERSION=\"3.0\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
    "xsi:noNamespaceSchemaLocation=\"http://www.mpi.nl/tools/elan/EAFv3.0.xsd\">\n"
    "    <HEADER MEDIA_FILE=\"\" TIME_UNITS=\"milliseconds\">\n"
    "        <MEDIA_DESCRIPTOR MEDIA_URL=\"file:///data/my%20take.wav\" MIME_TYPE=\"audio/x-wav\" "
    "RELATIVE_MEDIA_URL=\"./my take.wav\"/>\n"
    "        <PROPERTY NAME=\"lastUsedAnnotationId\">3</PROPERTY>\n"
    "    </HEADER>\n"
    "    <TIME_ORDER>\n"
    "        <TIME_SLOT TIME_SLOT_ID=\"ts1\" TIME_VALUE=\"0\"/>\n"
    "        <TIME_SLOT TIME_SLOT_ID=\"ts2\" TIME_VALUE=\"1460\"/>\n"
    "        <TIME_SLOT TIME_SLOT_ID=\"ts3\" TIME_VALUE=\"2000\"/>\n"
    "    </TIME_ORDER>\n"
    "    <TIER LINGUISTIC_TYPE_REF=\"default-lt\" TIER_ID=\"face\">\n"
    "        <ANNOTATION>\n"
    "            <ALIGNABLE_ANNOTATION ANNOTATION_ID=\"a1\" TIME_SLOT_REF1=\"ts1\" "
    "TIME_SLOT_REF2=\"ts2\">\n"
    "                <ANNOTATION_VALUE>A</ANNOTATION_VALUE>\n"
    "            </ALIGNABLE_ANNOTATION>\n"
    "        </ANNOTATION>\n"
    "        <ANNOTATION>\n"
    "            <ALIGNABLE_ANNOTATION ANNOTATION_ID=\"a2\" TIME_SLOT_REF1=\"ts2\" "
    "TIME_SLOT_REF2=\"ts3\">\n"
    "                <ANNOTATION_VALUE>B &amp; &lt;b&gt;</ANNOTATION_VALUE>\n"
    "            </ALIGNABLE_ANNOTATION>\n"
    "        </ANNOTATION>\n"
    "    </TIER>\n"
    "    <TIER LINGUISTIC_TYPE_REF=\"default-lt\" TIER_ID=\"head\">\n"
    "        <ANNOTATION>\n"
    "            <ALIGNABLE_ANNOTATION ANNOTATION_ID=\"a3\" TIME_SLOT_REF1=\"ts1\" "
    "TIME_SLOT_REF2=\"ts3\">\n"
    "                <ANNOTATION_VALUE>neutral</ANNOTATION_VALUE>\n"
    "            </ALIGNABLE_ANNOTATION>\n"
    "        </ANNOTATION>\n"
    "    </TIER>\n"
    "    <TIER LINGUISTIC_TYPE_REF=\"default-lt\" TIER_ID=\"flags\"/>\n"
    "    <LINGUISTIC_TYPE GRAPHIC_REFERENCES=\"false\" LINGUISTIC_TYPE_ID=\"default-lt\" "
    "TIME_ALIGNABLE=\"true\"/>\n"
    "    <CONSTRAINT DESCRIPTION=\"Time subdivision of parent annotation's time interval, no "
    "time gaps allowed within this interval\" STEREOTYPE=\"Time_Subdivision\"/>\n"
    "    <CONSTRAINT DESCRIPTION=\"Symbolic subdivision of a parent annotation. Annotations "
    "refering to the same parent are ordered\" STEREOTYPE=\"Symbolic_Subdivision\"/>\n"
    "    <CONSTRAINT DESCRIPTION=\"1-1 association with a parent annotation\" "
    "STEREOTYPE=\"Symbolic_Association\"/>\n"
    "    <CONSTRAINT DESCRIPTION=\"Time alignable annotations within the parent annotation's "
    "time interval, gaps are allowed\" STEREOTYPE=\"Included_In\"/>\n"
    "</ANNOTATION_DOCUMENT>\n";

/* What ELAN itself saves after a subdivision: slots without values, a
 * symbolic reference tier, a comment, single quotes, a character reference. */
static const char elan[] =
    "<?xml version='1.0' encoding='UTF-8'?>\n<!-- saved by ELAN -->\n"
    "<ANNOTATION_DOCUMENT AUTHOR='' DATE='2024-05-01T10:00:00+02:00' FORMAT='3.0' VERSION='3.0'>\n"
    "<HEADER MEDIA_FILE='' TIME_UNITS='milliseconds'><MEDIA_DESCRIPTOR MEDIA_URL='file:///x.wav' "
    "MIME_TYPE='audio/x-wav'/><PROPERTY "
    "NAME='URN'>urn:nl-mpi-tools-elan-eaf:1</PROPERTY></HEADER>\n"
    "<TIME_ORDER><TIME_SLOT TIME_SLOT_ID='ts1' TIME_VALUE='100'/><TIME_SLOT TIME_SLOT_ID='ts2'/>"
    "<TIME_SLOT TIME_SLOT_ID='ts3' TIME_VALUE='700'/></TIME_ORDER>\n"
    "<TIER TIER_ID='head' LINGUISTIC_TYPE_REF='lt'>\n"
    "<ANNOTATION><ALIGNABLE_ANNOTATION ANNOTATION_ID='a1' TIME_SLOT_REF1='ts1' "
    "TIME_SLOT_REF2='ts2'>"
    "<ANNOTATION_VALUE>osc</ANNOTATION_VALUE></ALIGNABLE_ANNOTATION></ANNOTATION>\n"
    "<ANNOTATION><ALIGNABLE_ANNOTATION ANNOTATION_ID='a2' TIME_SLOT_REF1='ts2' "
    "TIME_SLOT_REF2='ts3'>"
    "<ANNOTATION_VALUE>caf&#xE9;</ANNOTATION_VALUE></ALIGNABLE_ANNOTATION></ANNOTATION></TIER>\n"
    "<TIER TIER_ID='note' LINGUISTIC_TYPE_REF='sym' PARENT_REF='head'><ANNOTATION>"
    "<REF_ANNOTATION ANNOTATION_ID='a3' ANNOTATION_REF='a2'><ANNOTATION_VALUE><![CDATA[x<y]]>"
    "</ANNOTATION_VALUE></REF_ANNOTATION></ANNOTATION></TIER>\n"
    "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID='lt' TIME_ALIGNABLE='true'/>\n"
    "</ANNOTATION_DOCUMENT>\n";

static void test_golden(void)
{
    gelos_eaf e, back;
    gelos_diag d;
    size_t t;
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    gelos_diag_init(&d);
    gelos_eaf_init(&e);
    e.author = gelos_strdup("gelos");
    CHECK(gelos_eaf_add_media(&e, "/data/my take.wav", NULL, "./my take.wav") == GELOS_OK);
    CHECK(gelos_eaf_add_tier(&e, "face", &t) == GELOS_OK && t == 0);
    CHECK(gelos_eaf_add_tier(&e, "head", &t) == GELOS_OK && t == 1);
    CHECK(gelos_eaf_add_tier(&e, "flags", &t) == GELOS_OK && t == 2);
    CHECK(gelos_eaf_add_annotation(&e, 0, 0, 1.46, "A") == GELOS_OK);
    CHECK(gelos_eaf_add_annotation(&e, 0, 1.46, 2.0, "B & <b>") == GELOS_OK);
    CHECK(gelos_eaf_add_annotation(&e, 0, 1.0, 2.0, "overlap") == GELOS_ERR_INVALID);
    CHECK(gelos_eaf_add_annotation(&e, 1, 0, 2.0, "neutral") == GELOS_OK);
    CHECK_OK(gelos_eaf_write_file(f, &e, &d), &d);
    fclose(f);
    CHECK_MSG(n == strlen(golden) && memcmp(buf, golden, n) == 0, "wrote:\n%s", buf);
    CHECK_OK(gelos_eaf_read_mem(buf, n, "golden", &back, &d), &d);
    CHECK(back.n_tiers == 3 && back.n_slots == 3 && back.n_media == 1);
    if (back.n_tiers == 3) {
        CHECK(back.tiers[0].n == 2 && back.tiers[0].a[1].start == 1.46 &&
              back.tiers[0].a[1].end == 2.0);
        CHECK(strcmp(back.tiers[0].a[1].value, "B & <b>") == 0);
        CHECK(strcmp(back.tiers[1].a[0].value, "neutral") == 0 && back.tiers[2].n == 0);
        CHECK(strcmp(back.media[0].url, "file:///data/my%20take.wav") == 0);
        CHECK(strcmp(back.media[0].relative, "./my take.wav") == 0);
    }
    gelos_eaf_free(&back);
    gelos_eaf_free(&e);
    free(buf);
}

static void test_elan(void)
{
    gelos_eaf e;
    gelos_diag d;
    gelos_diag_init(&d);
    CHECK_OK(gelos_eaf_read_mem(elan, strlen(elan), "elan", &e, &d), &d);
    CHECK(e.n_tiers == 2 && e.n_slots == 3);
    if (e.n_tiers == 2) {
        CHECK(e.tiers[0].n == 2);
        CHECK_NEAR(e.tiers[0].a[0].start, 0.1, 1e-12);
        CHECK_NEAR(e.tiers[0].a[0].end, 0.4, 1e-12); /* unvalued slot: halfway */
        CHECK(strcmp(e.tiers[0].a[1].value, "caf\xC3\xA9") == 0);
        CHECK(strcmp(e.tiers[1].parent, "head") == 0 && e.tiers[1].n == 1);
        CHECK_NEAR(e.tiers[1].a[0].start, 0.4, 1e-12);
        CHECK_NEAR(e.tiers[1].a[0].end, 0.7, 1e-12);
        CHECK(strcmp(e.tiers[1].a[0].value, "x<y") == 0);
    }
    CHECK(strcmp(e.date, "2024-05-01T10:00:00+02:00") == 0);
    gelos_eaf_free(&e);
}

static void test_errors(void)
{
    gelos_eaf e;
    gelos_diag d;
    char *bad;
    gelos_diag_init(&d);
    CHECK(gelos_eaf_read_mem("<ROOT/>", 7, "root", &e, &d) == GELOS_ERR_FORMAT);
    CHECK(gelos_eaf_read_mem(elan, 300, "cut", &e, &d) == GELOS_ERR_TRUNCATED);
    bad = gelos_strdup(elan);
    memcpy(strstr(bad, "TIME_SLOT_REF2='ts3'"), "TIME_SLOT_REF2='tx3'", 20);
    CHECK(gelos_eaf_read_mem(bad, strlen(bad), "slot", &e, &d) == GELOS_ERR_FORMAT);
    CHECK(strstr(d.message, "unknown time slot") != NULL);
    gelos_free(bad);
    bad = gelos_strdup(elan);
    memcpy(strstr(bad, "</TIER>"), "</TIAR>", 7);
    CHECK(gelos_eaf_read_mem(bad, strlen(bad), "tag", &e, &d) == GELOS_ERR_FORMAT);
    CHECK(d.line == 8);
    gelos_free(bad);
    bad = gelos_strdup(elan);
    memcpy(strstr(bad, "milliseconds"), "PAL-frames  ", 12);
    CHECK(gelos_eaf_read_mem(bad, strlen(bad), "units", &e, &d) == GELOS_ERR_UNSUPPORTED);
    gelos_free(bad);
    bad = gelos_strdup(elan);
    memcpy(strstr(bad, "&#xE9;"), "&bogus", 6);
    CHECK(gelos_eaf_read_mem(bad, strlen(bad), "entity", &e, &d) == GELOS_ERR_FORMAT);
    gelos_free(bad);
    CHECK(e.n_tiers == 0 && e.tiers == NULL);
}

int main(void)
{
    test_golden();
    test_elan();
    test_errors();
    return tu_finish("test_eaf");
}
