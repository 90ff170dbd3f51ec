/* render_probe VIDEO Y0 Y1: decode a video with OpenCV's reader (through
 * gelos_video_reader) and print "frames W H fps moving max_diff": moving is
 * the number of successive frame pairs whose rows [Y0, Y1) (the faces, not
 * the clock above them) differ by more than 0.05 grey levels on average,
 * max_diff the largest such mean difference. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gelos_render.h"

int main(int argc, char **argv)
{
    gelos_video_reader *r;
    const gelos_canvas *f;
    gelos_diag d;
    gelos_status st;
    double fps = 0, max_diff = 0;
    unsigned char *prev = NULL, *cur = NULL;
    size_t frames = 0, moving = 0;
    int w = 0, h = 0, y0, y1;
    if (argc != 4) {
        fprintf(stderr, "usage: render_probe VIDEO Y0 Y1\n");
        return 2;
    }
    y0 = atoi(argv[2]);
    y1 = atoi(argv[3]);
    gelos_diag_init(&d);
    if ((st = gelos_video_reader_open(&r, argv[1], &fps, &d))) {
        char buf[1024];
        gelos_diag_format(&d, buf, sizeof buf);
        fprintf(stderr, "render_probe: %s\n", buf);
        return 1;
    }
    while ((st = gelos_video_reader_next(r, &f, &d)) == GELOS_OK) {
        size_t i, row;
        if (!frames) {
            w = gelos_canvas_width(f);
            h = gelos_canvas_height(f);
            if (y1 > h)
                y1 = h;
            prev = calloc((size_t)w * (size_t)h * 3, 1);
            cur = calloc((size_t)w * (size_t)h * 3, 1);
            if (!prev || !cur)
                return 1;
        }
        gelos_canvas_copy_rgb(f, cur);
        if (frames) {
            double sum = 0;
            row = (size_t)w * 3;
            for (i = (size_t)y0 * row; i < (size_t)y1 * row; i++)
                sum += abs(cur[i] - prev[i]);
            sum /= (double)row * (double)(y1 - y0);
            moving += sum > 0.05;
            if (sum > max_diff)
                max_diff = sum;
        }
        memcpy(prev, cur, (size_t)w * (size_t)h * 3);
        frames++;
    }
    gelos_video_reader_close(r);
    free(prev);
    free(cur);
    if (st != GELOS_ERR_NOT_FOUND)
        return 1;
    printf("%zu %d %d %.6g %zu %.4f\n", frames, w, h, fps, moving, max_diff);
    return 0;
}
