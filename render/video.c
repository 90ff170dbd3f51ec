/* Video files: the kind follows the name (.avi Motion-JPEG through
 * OpenCV, .mp4 and .webm through ffmpeg); frames go to a temporary name
 * beside the target, renamed over it only when the file is complete. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gelos_guard.h"
#include "render_internal.h"

struct gelos_video {
    char *path, *tmp;
    int slot; /* tmp in the cleanup registry, so SIGINT/SIGTERM remove it */
    int width, height;
    gelos_video_kind kind;
    rnd_mjpeg *mjpeg;
    rnd_ffmpeg *ff;
};

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix), i;
    if (n < k)
        return 0;
    for (i = 0; i < k; i++) {
        char a = s[n - k + i], b = suffix[i];
        if (a >= 'A' && a <= 'Z')
            a = (char)(a - 'A' + 'a');
        if (a != b)
            return 0;
    }
    return 1;
}

gelos_video_kind gelos_video_kind_of(const char *path)
{
    if (ends_with(path, ".mp4") || ends_with(path, ".m4v"))
        return GELOS_VIDEO_MP4;
    if (ends_with(path, ".webm"))
        return GELOS_VIDEO_WEBM;
    if (ends_with(path, ".avi"))
        return GELOS_VIDEO_AVI;
    return GELOS_VIDEO_UNKNOWN;
}

/* A fresh empty file path.tmp-<pid>-<n><suffix>, created and registered
 * (its slot in *slot) as one step of the cleanup registry; the suffix lets
 * OpenCV pick its container by name. */
static char *temp_beside(const char *path, const char *suffix, int *slot, gelos_diag *d,
                         gelos_status *st)
{
    unsigned n;
    for (n = 0; n < 1000; n++) {
        char *tmp = gelos_asprintf("%s.tmp-%ld-%u%s", path, (long)getpid(), n, suffix);
        int fd;
        mode_t um;
        if (!tmp) {
            *st = gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
            return NULL;
        }
        if ((*st = gelos_cleanup_enter(path, d)) != GELOS_OK) {
            gelos_free(tmp);
            return NULL;
        }
        um = umask(0);
        umask(um);
        fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0666 & ~um);
        if (fd >= 0)
            *slot = gelos_cleanup_add(tmp, 0);
        gelos_cleanup_leave();
        if (fd >= 0) {
            close(fd);
            return tmp;
        }
        gelos_free(tmp);
        if (errno != EEXIST) {
            *st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1,
                                 "cannot create a file beside it: %s", strerror(errno));
            return NULL;
        }
    }
    *st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot create a file beside it");
    return NULL;
}

gelos_status gelos_video_open_with(gelos_video **out, const char *path, int width, int height,
                                   double fps, const gelos_video_opts *o, gelos_diag *d)
{
    gelos_video *v = NULL;
    gelos_status st = GELOS_OK;
    gelos_video_kind kind = gelos_video_kind_of(path);
    char *program = NULL;

    *out = NULL;
    if (width < 16 || height < 16 || width > 8192 || height > 8192 || !(fps > 0 && fps <= 1000))
        return gelos_diag_set(d, GELOS_ERR_RANGE, path, 0, 0, -1,
                              "a video of %d x %d pixels at %g fps: expected 16..8192 pixels a "
                              "side and 0..1000 fps",
                              width, height, fps);
    if (kind == GELOS_VIDEO_UNKNOWN)
        return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, path, 0, 0, -1,
                              "expected a name ending in .mp4, .webm or .avi");
    if (kind != GELOS_VIDEO_AVI) {
        program = o && o->ffmpeg ? gelos_strdup(o->ffmpeg) : gelos_ffmpeg_find();
        if (!program)
            return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1,
                                  "writing %s needs the ffmpeg program (Debian ffmpeg), not "
                                  "found on PATH; a .avi needs nothing more",
                                  kind == GELOS_VIDEO_MP4 ? "MP4" : "WebM");
    }
    v = gelos_calloc(1, sizeof *v);
    if (!v || !(v->path = gelos_strdup(path))) {
        st = gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
        goto fail;
    }
    v->width = width;
    v->height = height;
    v->kind = kind;
    v->slot = -1;
    if (!(v->tmp = temp_beside(path, kind == GELOS_VIDEO_AVI ? ".avi" : "", &v->slot, d, &st)))
        goto fail;
    if (kind == GELOS_VIDEO_AVI)
        st = rnd_mjpeg_open(&v->mjpeg, v->tmp, path, width, height, fps, d);
    else
        st = rnd_ffmpeg_open(&v->ff, program, v->tmp, path, kind == GELOS_VIDEO_WEBM, width, height,
                             fps, o ? o->audio : NULL, d);
    if (st)
        goto fail;
    gelos_free(program);
    *out = v;
    return GELOS_OK;
fail:
    gelos_free(program);
    if (v) {
        if (v->tmp)
            remove(v->tmp);
        gelos_cleanup_remove(v->slot);
        gelos_free(v->tmp);
        gelos_free(v->path);
        gelos_free(v);
    }
    return st;
}

gelos_status gelos_video_open(gelos_video **out, const char *path, int width, int height,
                              double fps, gelos_diag *d)
{
    return gelos_video_open_with(out, path, width, height, fps, NULL, d);
}

gelos_video_kind gelos_video_kind_get(const gelos_video *v)
{
    return v->kind;
}

gelos_status gelos_video_add(gelos_video *v, const gelos_canvas *c, gelos_diag *d)
{
    if (gelos_canvas_width(c) != v->width || gelos_canvas_height(c) != v->height)
        return gelos_diag_set(d, GELOS_ERR_INVALID, v->path, 0, 0, -1,
                              "a frame of %d x %d pixels in a video of %d x %d",
                              gelos_canvas_width(c), gelos_canvas_height(c), v->width, v->height);
    if (v->mjpeg)
        return rnd_mjpeg_write(v->mjpeg, c, v->path, d);
    return rnd_ffmpeg_write(v->ff, c, v->path, d);
}

static void video_release(gelos_video *v)
{
    gelos_cleanup_remove(v->slot);
    gelos_free(v->tmp);
    gelos_free(v->path);
    gelos_free(v);
}

void gelos_video_abort(gelos_video *v)
{
    if (!v)
        return;
    if (v->mjpeg)
        (void)rnd_mjpeg_close(v->mjpeg, v->path, NULL);
    rnd_ffmpeg_kill(v->ff);
    remove(v->tmp);
    video_release(v);
}

gelos_status gelos_video_close(gelos_video *v, gelos_diag *d)
{
    gelos_status st;
    if (v->mjpeg)
        st = rnd_mjpeg_close(v->mjpeg, v->path, d);
    else
        st = rnd_ffmpeg_close(v->ff, v->path, d);
    if (!st && (st = gelos_cleanup_enter(v->path, d)) == GELOS_OK) {
        if (rename(v->tmp, v->path) != 0)
            st = gelos_diag_set(d, GELOS_ERR_IO, v->path, 0, 0, -1, "cannot rename %s: %s", v->tmp,
                                strerror(errno));
        gelos_cleanup_leave();
    }
    if (st)
        remove(v->tmp);
    else
        gelos_commit_note(v->path);
    video_release(v);
    return st;
}
