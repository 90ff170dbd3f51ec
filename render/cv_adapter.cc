// The canvas of gelos_render.h on OpenCV: the only file of gelos that
// includes OpenCV. Every OpenCV call is made inside a try block, so an
// exception (cv::Exception, std::bad_alloc) becomes a gelos_status and
// never crosses into C. Built as the module gelos-opencv.so, which render
// loads on first use (cv_backend.h); its one exported symbol is the table
// at the end of this file.
//
// OpenCV stores pixels as BGR; the canvas API speaks RGB.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <cstring>
#include <vector>

#include "cv_backend.h"

struct gelos_canvas {
    cv::Mat img; // CV_8UC3, BGR
};

namespace
{

// Sub-pixel precision of the drawing calls (cv::LINE_AA with shift bits).
constexpr int kShift = 4;
constexpr double kScale = 1 << kShift;

cv::Scalar bgr(gelos_rgb c)
{
    return cv::Scalar(c.b, c.g, c.r);
}

bool finite2(double x, double y)
{
    return std::isfinite(x) && std::isfinite(y);
}

// Coordinates far outside the canvas are clamped so the fixed-point
// conversion cannot overflow; the drawing is clipped by OpenCV anyway.
int fix(double v)
{
    const double lim = 1e6;
    if (v > lim)
        v = lim;
    if (v < -lim)
        v = -lim;
    return static_cast<int>(std::lround(v * kScale));
}

cv::Point pt(double x, double y)
{
    return cv::Point(fix(x), fix(y));
}

// Hershey simplex font: scale 1 is about 22 pixels high for capitals.
double font_scale(double size)
{
    return size / 22.0;
}
int font_thickness(double size)
{
    return size >= 20 ? 2 : 1;
}

} // namespace

extern "C" {

gelos_status gelos_canvas_new(gelos_canvas **out, int width, int height, gelos_rgb bg,
                              gelos_diag *d)
{
    *out = nullptr;
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
        return gelos_diag_set(d, GELOS_ERR_RANGE, "", 0, 0, -1,
                              "canvas of %d x %d pixels: each side must be 1..16384", width,
                              height);
    gelos_canvas *c = static_cast<gelos_canvas *>(gelos_calloc(1, sizeof *c));
    if (!c)
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    try {
        new (&c->img) cv::Mat(height, width, CV_8UC3, bgr(bg));
    } catch (const std::exception &e) {
        gelos_free(c);
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, "", 0, 0, -1, "OpenCV: %s", e.what());
    }
    *out = c;
    return GELOS_OK;
}

void gelos_canvas_free(gelos_canvas *c)
{
    if (!c)
        return;
    c->img.~Mat();
    gelos_free(c);
}

int gelos_canvas_width(const gelos_canvas *c)
{
    return c->img.cols;
}
int gelos_canvas_height(const gelos_canvas *c)
{
    return c->img.rows;
}

gelos_rgb gelos_canvas_pixel(const gelos_canvas *c, int x, int y)
{
    gelos_rgb k = {0, 0, 0};
    if (x < 0 || y < 0 || x >= c->img.cols || y >= c->img.rows)
        return k;
    const cv::Vec3b &v = c->img.at<cv::Vec3b>(y, x);
    k.r = v[2];
    k.g = v[1];
    k.b = v[0];
    return k;
}

void gelos_canvas_line(gelos_canvas *c, double x0, double y0, double x1, double y1, gelos_rgb col,
                       int thickness)
{
    if (!finite2(x0, y0) || !finite2(x1, y1))
        return;
    try {
        cv::line(c->img, pt(x0, y0), pt(x1, y1), bgr(col), thickness < 1 ? 1 : thickness,
                 cv::LINE_AA, kShift);
    } catch (const std::exception &) {
    }
}

void gelos_canvas_polyline(gelos_canvas *c, const double *xy, size_t n, gelos_rgb col,
                           int thickness)
{
    try {
        std::vector<cv::Point> run;
        auto flush = [&]() {
            if (run.size() >= 2)
                cv::polylines(c->img, run, false, bgr(col), thickness < 1 ? 1 : thickness,
                              cv::LINE_AA, kShift);
            run.clear();
        };
        for (size_t i = 0; i < n; i++) {
            if (!finite2(xy[2 * i], xy[2 * i + 1])) {
                flush();
                continue;
            }
            run.push_back(pt(xy[2 * i], xy[2 * i + 1]));
        }
        flush();
    } catch (const std::exception &) {
    }
}

void gelos_canvas_circle(gelos_canvas *c, double x, double y, double radius, gelos_rgb col,
                         int filled)
{
    if (!finite2(x, y) || !(radius > 0))
        return;
    try {
        cv::circle(c->img, pt(x, y), fix(radius), bgr(col), filled ? cv::FILLED : 1, cv::LINE_AA,
                   kShift);
    } catch (const std::exception &) {
    }
}

void gelos_canvas_rect(gelos_canvas *c, double x0, double y0, double x1, double y1, gelos_rgb col,
                       double alpha, int filled)
{
    if (!finite2(x0, y0) || !finite2(x1, y1))
        return;
    try {
        if (!filled) {
            cv::rectangle(c->img, cv::Point((int)std::lround(x0), (int)std::lround(y0)),
                          cv::Point((int)std::lround(x1), (int)std::lround(y1)), bgr(col), 1,
                          cv::LINE_8);
            return;
        }
        int ax = (int)std::floor(std::fmin(x0, x1)), bx = (int)std::ceil(std::fmax(x0, x1));
        int ay = (int)std::floor(std::fmin(y0, y1)), by = (int)std::ceil(std::fmax(y0, y1));
        cv::Rect r = cv::Rect(ax, ay, bx - ax, by - ay) & cv::Rect(0, 0, c->img.cols, c->img.rows);
        if (r.width <= 0 || r.height <= 0)
            return;
        if (alpha >= 1.0) {
            c->img(r).setTo(bgr(col));
            return;
        }
        if (alpha <= 0)
            return;
        cv::Mat roi = c->img(r);
        cv::Mat fill(roi.size(), roi.type(), bgr(col));
        cv::addWeighted(fill, alpha, roi, 1.0 - alpha, 0.0, roi);
    } catch (const std::exception &) {
    }
}

void gelos_canvas_text_extent(const char *text, double size, int *w, int *h)
{
    int base = 0;
    *w = *h = 0;
    try {
        cv::Size s = cv::getTextSize(text ? text : "", cv::FONT_HERSHEY_SIMPLEX, font_scale(size),
                                     font_thickness(size), &base);
        *w = s.width;
        *h = s.height + base;
    } catch (const std::exception &) {
    }
}

void gelos_canvas_text(gelos_canvas *c, double x, double y, const char *text, double size,
                       gelos_rgb col, int anchor)
{
    if (!text || !*text || !finite2(x, y))
        return;
    try {
        int base = 0;
        double fs = font_scale(size);
        int th = font_thickness(size);
        cv::Size s = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, fs, th, &base);
        int w = s.width, h = s.height + base + 2;
        int hx = anchor & 3, vy = anchor & 12;
        if (anchor & GELOS_TEXT_VERTICAL) {
            // Draw horizontally on a patch copied from the canvas turned a
            // quarter clockwise, then turn it back: the text reads upwards.
            int pw = w + 2, ph = h;
            double ox = hx == GELOS_TEXT_CENTER ? -ph / 2.0 : hx == GELOS_TEXT_RIGHT ? -ph : 0;
            double oy = vy == GELOS_TEXT_MIDDLE ? -pw / 2.0 : vy == GELOS_TEXT_BOTTOM ? -pw : 0;
            cv::Rect dst((int)std::lround(x + ox), (int)std::lround(y + oy), ph, pw);
            cv::Rect clip = dst & cv::Rect(0, 0, c->img.cols, c->img.rows);
            if (clip != dst || dst.width <= 0)
                return; // a clipped vertical label is not worth drawing
            cv::Mat turned;
            cv::rotate(c->img(dst), turned, cv::ROTATE_90_CLOCKWISE);
            cv::putText(turned, text, cv::Point(1, s.height + 1), cv::FONT_HERSHEY_SIMPLEX, fs,
                        bgr(col), th, cv::LINE_AA);
            cv::Mat back;
            cv::rotate(turned, back, cv::ROTATE_90_COUNTERCLOCKWISE);
            back.copyTo(c->img(dst));
            return;
        }
        double ox = hx == GELOS_TEXT_CENTER ? -w / 2.0 : hx == GELOS_TEXT_RIGHT ? -w : 0;
        double oy = vy == GELOS_TEXT_MIDDLE   ? s.height / 2.0
                    : vy == GELOS_TEXT_BOTTOM ? -base
                                              : s.height;
        cv::putText(c->img, text, cv::Point((int)std::lround(x + ox), (int)std::lround(y + oy)),
                    cv::FONT_HERSHEY_SIMPLEX, fs, bgr(col), th, cv::LINE_AA);
    } catch (const std::exception &) {
    }
}

gelos_status gelos_canvas_encode_png(const gelos_canvas *c, unsigned char **buf, size_t *n,
                                     gelos_diag *d)
{
    *buf = nullptr;
    *n = 0;
    try {
        std::vector<uchar> out;
        std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 6};
        if (!cv::imencode(".png", c->img, out, params))
            return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, "", 0, 0, -1,
                                  "OpenCV could not encode the PNG");
        unsigned char *p = static_cast<unsigned char *>(gelos_malloc(out.size() ? out.size() : 1));
        if (!p)
            return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
        std::memcpy(p, out.data(), out.size());
        *buf = p;
        *n = out.size();
        return GELOS_OK;
    } catch (const std::bad_alloc &) {
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    } catch (const std::exception &e) {
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, "", 0, 0, -1, "OpenCV: %s", e.what());
    }
}

gelos_status gelos_canvas_write_png(const gelos_canvas *c, const char *path, gelos_diag *d)
{
    unsigned char *buf;
    size_t n;
    gelos_status st = gelos_canvas_encode_png(c, &buf, &n, d);
    if (st) {
        if (d && !d->path[0]) {
            char msg[sizeof d->message];
            std::memcpy(msg, d->message, sizeof msg);
            gelos_diag_set(d, st, path, 0, 0, -1, "%s", msg);
        }
        return st;
    }
    st = gelos_write_file_atomic(path, buf, n, d);
    gelos_free(buf);
    return st;
}

const unsigned char *rnd_canvas_bgr(const gelos_canvas *c)
{
    return c->img.data;
}

void gelos_canvas_copy_rgb(const gelos_canvas *c, unsigned char *rgb)
{
    try {
        cv::Mat dst(c->img.rows, c->img.cols, CV_8UC3, rgb);
        cv::cvtColor(c->img, dst, cv::COLOR_BGR2RGB);
    } catch (const std::exception &) {
    }
}

void gelos_canvas_triangle(gelos_canvas *c, const double xy[6], gelos_rgb col)
{
    if (!finite2(xy[0], xy[1]) || !finite2(xy[2], xy[3]) || !finite2(xy[4], xy[5]))
        return;
    try {
        cv::Point p[3] = {pt(xy[0], xy[1]), pt(xy[2], xy[3]), pt(xy[4], xy[5])};
        cv::fillConvexPoly(c->img, p, 3, bgr(col), cv::LINE_AA, kShift);
    } catch (const std::exception &) {
    }
}

void gelos_canvas_ellipse(gelos_canvas *c, double x, double y, double rx, double ry,
                          double angle_deg, gelos_rgb col, int filled)
{
    if (!finite2(x, y) || !finite2(rx, ry) || !std::isfinite(angle_deg) || rx < 0 || ry < 0)
        return;
    try {
        cv::ellipse(c->img, pt(x, y), cv::Size(fix(rx), fix(ry)), angle_deg, 0, 360, bgr(col),
                    filled ? cv::FILLED : 1, cv::LINE_AA, kShift);
    } catch (const std::exception &) {
    }
}

gelos_status gelos_canvas_paste(gelos_canvas *dst, const gelos_canvas *src, int x, int y)
{
    try {
        cv::Rect to(x, y, src->img.cols, src->img.rows);
        cv::Rect clip = to & cv::Rect(0, 0, dst->img.cols, dst->img.rows);
        if (clip.width <= 0 || clip.height <= 0)
            return GELOS_OK;
        src->img(cv::Rect(clip.x - x, clip.y - y, clip.width, clip.height)).copyTo(dst->img(clip));
        return GELOS_OK;
    } catch (const std::bad_alloc &) {
        return GELOS_ERR_NOMEM;
    } catch (const std::exception &) {
        return GELOS_ERR_DEPENDENCY;
    }
}

struct rnd_mjpeg {
    cv::VideoWriter writer;
};

gelos_status rnd_mjpeg_open(rnd_mjpeg **out, const char *tmp, const char *path, int width,
                            int height, double fps, gelos_diag *d)
{
    *out = nullptr;
    rnd_mjpeg *w = nullptr;
    try {
        w = new rnd_mjpeg;
        // OpenCV's own Motion-JPEG writer: no codec library, the same file
        // on every machine
        if (!w->writer.open(tmp, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                            fps, cv::Size(width, height), true)) {
            delete w;
            return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1,
                                  "OpenCV cannot write a Motion-JPEG AVI here");
        }
        *out = w;
        return GELOS_OK;
    } catch (const std::bad_alloc &) {
        delete w;
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    } catch (const std::exception &e) {
        delete w;
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1, "OpenCV: %s", e.what());
    }
}

gelos_status rnd_mjpeg_write(rnd_mjpeg *w, const gelos_canvas *c, const char *path, gelos_diag *d)
{
    try {
        w->writer.write(c->img);
        return GELOS_OK;
    } catch (const std::bad_alloc &) {
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    } catch (const std::exception &e) {
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1, "OpenCV: %s", e.what());
    }
}

gelos_status rnd_mjpeg_close(rnd_mjpeg *w, const char *path, gelos_diag *d)
{
    gelos_status st = GELOS_OK;
    if (!w)
        return GELOS_OK;
    try {
        w->writer.release();
    } catch (const std::exception &e) {
        st = gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1, "OpenCV: %s", e.what());
    }
    delete w;
    return st;
}

struct gelos_video_reader {
    cv::VideoCapture cap;
    gelos_canvas frame;
};

gelos_status gelos_video_reader_open(gelos_video_reader **out, const char *path, double *fps,
                                     gelos_diag *d)
{
    *out = nullptr;
    gelos_video_reader *r = nullptr;
    try {
        r = new gelos_video_reader;
        // a Motion-JPEG AVI through OpenCV's own reader (every build has
        // it), anything else through the backends this OpenCV was built
        // with (Debian's: ffmpeg)
        if (gelos_video_kind_of(path) == GELOS_VIDEO_AVI)
            r->cap.open(path, cv::CAP_OPENCV_MJPEG);
        else
            r->cap.open(path, cv::CAP_ANY);
        if (!r->cap.isOpened()) {
            delete r;
            return gelos_diag_set(d, GELOS_ERR_FORMAT, path, 0, 0, -1,
                                  "OpenCV cannot open it as a video");
        }
        if (fps)
            *fps = r->cap.get(cv::CAP_PROP_FPS);
        *out = r;
        return GELOS_OK;
    } catch (const std::bad_alloc &) {
        delete r;
        return gelos_diag_set(d, GELOS_ERR_NOMEM, path, 0, 0, -1, "out of memory");
    } catch (const std::exception &e) {
        delete r;
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, path, 0, 0, -1, "OpenCV: %s", e.what());
    }
}

gelos_status gelos_video_reader_next(gelos_video_reader *r, const gelos_canvas **frame,
                                     gelos_diag *d)
{
    *frame = nullptr;
    try {
        cv::Mat m;
        if (!r->cap.read(m) || m.empty())
            return GELOS_ERR_NOT_FOUND;
        if (m.type() != CV_8UC3)
            return gelos_diag_set(d, GELOS_ERR_UNSUPPORTED, "", 0, 0, -1,
                                  "a frame of OpenCV type %d, expected 8-bit BGR", m.type());
        r->frame.img = m;
        *frame = &r->frame;
        return GELOS_OK;
    } catch (const std::bad_alloc &) {
        return gelos_diag_set(d, GELOS_ERR_NOMEM, "", 0, 0, -1, "out of memory");
    } catch (const std::exception &e) {
        return gelos_diag_set(d, GELOS_ERR_DEPENDENCY, "", 0, 0, -1, "OpenCV: %s", e.what());
    }
}

void gelos_video_reader_close(gelos_video_reader *r)
{
    try {
        delete r;
    } catch (...) {
    }
}

gelos_status gelos_video_probe(const char *path, size_t *frames, int *width, int *height,
                               double *fps, gelos_diag *d)
{
    gelos_video_reader *r;
    const gelos_canvas *f;
    gelos_status st;
    *frames = 0;
    *width = *height = 0;
    if ((st = gelos_video_reader_open(&r, path, fps, d)))
        return st;
    while ((st = gelos_video_reader_next(r, &f, d)) == GELOS_OK) {
        if (!*frames) {
            *width = f->img.cols;
            *height = f->img.rows;
        }
        (*frames)++;
    }
    gelos_video_reader_close(r);
    return st == GELOS_ERR_NOT_FOUND ? GELOS_OK : st;
}

void rnd_cv_host_set(const rnd_cv_host *h);

static const rnd_cv_backend kBackend = {
    GELOS_CV_BACKEND_VERSION, sizeof(rnd_cv_backend),   gelos_canvas_new,
    gelos_canvas_free,        gelos_canvas_width,       gelos_canvas_height,
    gelos_canvas_pixel,       gelos_canvas_line,        gelos_canvas_polyline,
    gelos_canvas_circle,      gelos_canvas_rect,        gelos_canvas_text,
    gelos_canvas_text_extent, gelos_canvas_encode_png,  gelos_canvas_write_png,
    gelos_canvas_copy_rgb,    gelos_canvas_triangle,    gelos_canvas_ellipse,
    gelos_canvas_paste,       rnd_canvas_bgr,           rnd_mjpeg_open,
    rnd_mjpeg_write,          rnd_mjpeg_close,          gelos_video_reader_open,
    gelos_video_reader_next,  gelos_video_reader_close, gelos_video_probe};

__attribute__((visibility("default"))) const rnd_cv_backend *
gelos_opencv_backend(const rnd_cv_host *host);

const rnd_cv_backend *gelos_opencv_backend(const rnd_cv_host *host)
{
    if (!host || host->version != GELOS_CV_BACKEND_VERSION)
        return nullptr;
    rnd_cv_host_set(host);
    return &kBackend;
}

} // extern "C"
