/* Videos browsers play, through the ffmpeg program (Debian ffmpeg): raw
 * bgr24 frames go to its standard input, it encodes H.264 in MP4 (or VP9 in
 * WebM) and muxes the take's WAV in. It is a program found on PATH at run
 * time, not a library gelos links: a machine without it still writes
 * Motion-JPEG AVI files through OpenCV.
 *
 * The frames travel over a socket pair rather than a pipe: send() with
 * MSG_NOSIGNAL reports an ffmpeg that died as EPIPE instead of raising
 * SIGPIPE in the host program, whose signal handling the library must not
 * touch. ffmpeg's messages go to an anonymous file; the last line of it is
 * the diagnostic when ffmpeg fails. */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "render_internal.h"

extern char **environ;

struct rnd_ffmpeg {
    pid_t pid;
    int fd; /* our end of the socket pair, -1 once closed */
    FILE *log;
    size_t frame_bytes;
    int width, height;
};

char *gelos_ffmpeg_find(void)
{
    const char *path = getenv("PATH"), *p;
    if (!path || !*path)
        return NULL;
    for (p = path;;) {
        const char *end = strchr(p, ':');
        size_t n = end ? (size_t)(end - p) : strlen(p);
        /* an empty PATH entry is the current folder (POSIX) */
        char *cand = n ? gelos_asprintf("%.*s/ffmpeg", (int)n, p) : gelos_asprintf("./ffmpeg");
        struct stat sb;
        if (cand && stat(cand, &sb) == 0 && S_ISREG(sb.st_mode) && access(cand, X_OK) == 0)
            return cand;
        gelos_free(cand);
        if (!end)
            return NULL;
        p = end + 1;
    }
}

/* The last non-empty line ffmpeg wrote, into buf[size]. */
static void last_line(FILE *log, char *buf, size_t size)
{
    char line[512];
    buf[0] = '\0';
    if (!log || fseek(log, 0, SEEK_SET) != 0)
        return;
    while (fgets(line, sizeof line, log)) {
        size_t n = strlen(line);
        while (n && (line[n - 1] == '\n' || line[n - 1] == '\r'))
            line[--n] = '\0';
        if (n)
            snprintf(buf, size, "%s", line);
    }
}

/* ffmpeg's arguments into argv[48] (NULL-terminated): size ("WxH") and
 * rate frames per second of raw bgr24 on standard input, the WAV audio
 * when not NULL, encoded as VP9/Opus in WebM (webm) or H.264/AAC in MP4
 * into tmp. */
static void ffmpeg_argv(const char **argv, const char *program, const char *tmp, int webm,
                        const char *audio, const char *size, const char *rate)
{
    size_t a = 0;
    argv[a++] = program;
    argv[a++] = "-hide_banner";
    argv[a++] = "-loglevel";
    argv[a++] = "error";
    argv[a++] = "-y";
    argv[a++] = "-f";
    argv[a++] = "rawvideo";
    argv[a++] = "-pix_fmt";
    argv[a++] = "bgr24";
    argv[a++] = "-video_size";
    argv[a++] = size;
    argv[a++] = "-framerate";
    argv[a++] = rate;
    argv[a++] = "-i";
    argv[a++] = "pipe:0";
    if (audio) {
        argv[a++] = "-i";
        argv[a++] = audio;
    }
    argv[a++] = "-map";
    argv[a++] = "0:v:0";
    if (audio) {
        argv[a++] = "-map";
        argv[a++] = "1:a:0";
    }
    argv[a++] = "-threads";
    argv[a++] = "2";
    argv[a++] = "-pix_fmt";
    argv[a++] = "yuv420p";
    if (webm) {
        argv[a++] = "-c:v";
        argv[a++] = "libvpx-vp9";
        argv[a++] = "-b:v";
        argv[a++] = "0";
        argv[a++] = "-crf";
        argv[a++] = "33";
        argv[a++] = "-deadline";
        argv[a++] = "realtime";
        if (audio) {
            argv[a++] = "-c:a";
            argv[a++] = "libopus";
        }
        argv[a++] = "-f";
        argv[a++] = "webm";
    } else {
        argv[a++] = "-c:v";
        argv[a++] = "libx264";
        argv[a++] = "-preset";
        argv[a++] = "veryfast";
        argv[a++] = "-crf";
        argv[a++] = "20";
        /* the index first, so a browser starts playing before the end */
        argv[a++] = "-movflags";
        argv[a++] = "+faststart";
        if (audio) {
            argv[a++] = "-c:a";
            argv[a++] = "aac";
            argv[a++] = "-b:a";
            argv[a++] = "128k";
        }
        argv[a++] = "-f";
        argv[a++] = "mp4";
    }
    argv[a++] = tmp;
    argv[a] = NULL;
}

/* ffmpeg started as w->pid with child_in (its standard input), /dev/null
 * (devnull, standard output) and w->log (standard error). Returns 0 or
 * the posix_spawn error number; w->pid is -1 then. */
static int ffmpeg_spawn(rnd_ffmpeg *w, const char *program, const char **argv, int child_in,
                        int devnull)
{
    posix_spawn_file_actions_t fa;
    int rc;
    if ((rc = posix_spawn_file_actions_init(&fa)) != 0)
        return rc;
    if ((rc = posix_spawn_file_actions_adddup2(&fa, child_in, 0)) != 0 ||
        (rc = posix_spawn_file_actions_adddup2(&fa, devnull, 1)) != 0 ||
        (rc = posix_spawn_file_actions_adddup2(&fa, fileno(w->log), 2)) != 0 ||
        (rc = posix_spawn_file_actions_addclose(&fa, child_in)) != 0 ||
        (rc = posix_spawn_file_actions_addclose(&fa, devnull)) != 0) {
        posix_spawn_file_actions_destroy(&fa);
        return rc;
    }
    rc = posix_spawn(&w->pid, program, &fa, NULL, (char *const *)argv, environ);
    if (rc != 0)
        w->pid = -1;
    posix_spawn_file_actions_destroy(&fa);
    return rc;
}

gelos_status rnd_ffmpeg_open(rnd_ffmpeg **out, const char *program, const char *tmp,
                             const char *path, int webm, int width, int height, double fps,
                             const char *audio, gelos_diag *d)
{
    rnd_ffmpeg *w = NULL;
    int sv[2] = {-1, -1}, devnull = -1, rc;
    char size[32], rate[32];
    const char *argv[48];
    gelos_status st;

    *out = NULL;
    if ((width | height) & 1)
        return gelos_diag_set(d, GELOS_ERR_RANGE, path, 0, 0, -1,
                              "a video of %d x %d pixels: H.264 and VP9 need even sides", width,
                              height);
    w = gelos_calloc(1, sizeof *w);
    if (!w)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    w->pid = -1;
    w->fd = -1;
    w->width = width;
    w->height = height;
    w->frame_bytes = (size_t)width * (size_t)height * 3;
    w->log = tmpfile();
    if (!w->log) {
        st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1,
                            "cannot create a file for ffmpeg's messages: %s", strerror(errno));
        goto fail;
    }
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, sv) != 0 || (devnull = open("/dev/null", O_RDWR)) < 0) {
        st = gelos_diag_set(d, GELOS_ERR_IO, path, 0, 0, -1, "cannot connect to ffmpeg: %s",
                            strerror(errno));
        goto fail;
    }
    /* ours must not stay open in the child, or ffmpeg never sees the end */
    (void)fcntl(sv[0], F_SETFD, FD_CLOEXEC);
    snprintf(size, sizeof size, "%dx%d", width, height);
    gelos_snprintf_c(rate, sizeof rate, "%.9g", fps);
    ffmpeg_argv(argv, program, tmp, webm, audio, size, rate);
    if ((rc = ffmpeg_spawn(w, program, argv, sv[1], devnull)) != 0) {
        st = gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1, "cannot start %s: %s", program,
                            strerror(rc));
        goto fail;
    }
    close(sv[1]);
    close(devnull);
    w->fd = sv[0];
    *out = w;
    return GELOS_OK;

fail:
    if (sv[0] >= 0)
        close(sv[0]);
    if (sv[1] >= 0)
        close(sv[1]);
    if (devnull >= 0)
        close(devnull);
    if (w && w->log)
        fclose(w->log);
    gelos_free(w);
    return st;
}

gelos_status rnd_ffmpeg_write(rnd_ffmpeg *w, const gelos_canvas *c, const char *path, gelos_diag *d)
{
    const unsigned char *p = rnd_canvas_bgr(c);
    size_t off = 0;
    if (w->fd < 0)
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1, "ffmpeg has stopped");
    while (off < w->frame_bytes) {
        ssize_t k = send(w->fd, p + off, w->frame_bytes - off, MSG_NOSIGNAL);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0) {
            char msg[512];
            int e = errno;
            /* it stopped reading: wait for it and say why */
            close(w->fd);
            w->fd = -1;
            if (w->pid > 0)
                (void)waitpid(w->pid, NULL, 0);
            w->pid = -1;
            last_line(w->log, msg, sizeof msg);
            return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1,
                                  "ffmpeg stopped reading frames (%s)%s%s", strerror(e),
                                  msg[0] ? ": " : "", msg);
        }
        off += (size_t)k;
    }
    return GELOS_OK;
}

gelos_status rnd_ffmpeg_close(rnd_ffmpeg *w, const char *path, gelos_diag *d)
{
    gelos_status st = GELOS_OK;
    int status = 0;
    if (!w)
        return GELOS_OK;
    if (w->fd >= 0)
        close(w->fd);
    w->fd = -1;
    if (w->pid > 0) {
        pid_t r;
        while ((r = waitpid(w->pid, &status, 0)) < 0 && errno == EINTR)
            ;
        if (r < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            char msg[512];
            last_line(w->log, msg, sizeof msg);
            if (r >= 0 && WIFSIGNALED(status))
                st = gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1,
                                    "ffmpeg was stopped by signal %d", WTERMSIG(status));
            else
                st = gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1,
                                    "ffmpeg failed (exit %d)%s%s",
                                    r >= 0 && WIFEXITED(status) ? WEXITSTATUS(status) : -1,
                                    msg[0] ? ": " : "", msg);
        }
    } else {
        char msg[512];
        last_line(w->log, msg, sizeof msg);
        st = gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1, "ffmpeg has stopped%s%s",
                            msg[0] ? ": " : "", msg);
    }
    fclose(w->log);
    gelos_free(w);
    return st;
}

void rnd_ffmpeg_kill(rnd_ffmpeg *w)
{
    if (!w)
        return;
    if (w->fd >= 0)
        close(w->fd);
    if (w->pid > 0) {
        kill(w->pid, SIGTERM);
        while (waitpid(w->pid, NULL, 0) < 0 && errno == EINTR)
            ;
    }
    fclose(w->log);
    gelos_free(w);
}
