/* io/json.c: output checked byte for byte, and parsed back by Python's json
 * module when python3 is available. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_json.h"
#include "testutil.h"

int main(void)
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
            snprintf(cmd, sizeof cmd,
                     "python3 -c 'import json,sys; d=json.load(open(sys.argv[1],encoding=\"utf-8\")); "
                     "sys.exit(0 if [t[\"i\"] for t in d[\"takes\"]]==[0,1,2] and d[\"takes\"][0][\"name\"]==\"s\\u00e9\" else 1)' %s",
                     path);
            CHECK(system(cmd) == 0);
        } else {
            fprintf(stderr, "python3 not available: the independent JSON parse was skipped\n");
        }
    }
    return tu_finish("test_json");
}
