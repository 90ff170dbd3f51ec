/* Rotations: unit quaternions (w, x, y, z), row-major matrices, and the
 * Euler angles of the take (R = Ry(yaw) * Rx(pitch) * Rz(roll), degrees).
 * See gelos_take.h for the frames and signs. */
#include <math.h>

#include "gelos_take.h"

#define DEG (180.0 / 3.14159265358979323846)

void gelos_quat_normalize(double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    int i;
    if (!(n > 0.0) || !isfinite(n)) {
        q[0] = 1.0;
        q[1] = q[2] = q[3] = 0.0;
        return;
    }
    for (i = 0; i < 4; i++)
        q[i] /= n;
}

void gelos_quat_to_matrix(const double q[4], double r[9])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    r[0] = 1 - 2 * (y * y + z * z);
    r[1] = 2 * (x * y - w * z);
    r[2] = 2 * (x * z + w * y);
    r[3] = 2 * (x * y + w * z);
    r[4] = 1 - 2 * (x * x + z * z);
    r[5] = 2 * (y * z - w * x);
    r[6] = 2 * (x * z - w * y);
    r[7] = 2 * (y * z + w * x);
    r[8] = 1 - 2 * (x * x + y * y);
}

/* Shepperd's method: pick the largest of w, x, y, z to divide by. */
void gelos_matrix_to_quat(const double r[9], double q[4])
{
    double tr = r[0] + r[4] + r[8], s;
    if (tr > 0) {
        s = sqrt(tr + 1.0) * 2;
        q[0] = 0.25 * s;
        q[1] = (r[7] - r[5]) / s;
        q[2] = (r[2] - r[6]) / s;
        q[3] = (r[3] - r[1]) / s;
    } else if (r[0] > r[4] && r[0] > r[8]) {
        s = sqrt(1.0 + r[0] - r[4] - r[8]) * 2;
        q[0] = (r[7] - r[5]) / s;
        q[1] = 0.25 * s;
        q[2] = (r[1] + r[3]) / s;
        q[3] = (r[2] + r[6]) / s;
    } else if (r[4] > r[8]) {
        s = sqrt(1.0 + r[4] - r[0] - r[8]) * 2;
        q[0] = (r[2] - r[6]) / s;
        q[1] = (r[1] + r[3]) / s;
        q[2] = 0.25 * s;
        q[3] = (r[5] + r[7]) / s;
    } else {
        s = sqrt(1.0 + r[8] - r[0] - r[4]) * 2;
        q[0] = (r[3] - r[1]) / s;
        q[1] = (r[2] + r[6]) / s;
        q[2] = (r[5] + r[7]) / s;
        q[3] = 0.25 * s;
    }
    if (q[0] < 0) {
        q[0] = -q[0];
        q[1] = -q[1];
        q[2] = -q[2];
        q[3] = -q[3];
    }
    gelos_quat_normalize(q);
}

/* With R = Ry(a) Rx(b) Rz(c): r[5] = -sin b, r[2] = sin a cos b,
 * r[8] = cos a cos b, r[3] = cos b sin c, r[4] = cos b cos c. */
void gelos_quat_to_euler(const double q[4], double e[3])
{
    double r[9], sb;
    gelos_quat_to_matrix(q, r);
    sb = -r[5];
    if (sb > 1.0)
        sb = 1.0;
    if (sb < -1.0)
        sb = -1.0;
    e[1] = asin(sb) * DEG;
    if (fabs(sb) < 1.0 - 1e-12) {
        e[0] = atan2(r[2], r[8]) * DEG;
        e[2] = atan2(r[3], r[4]) * DEG;
    } else {
        /* gimbal lock: only yaw -/+ roll is defined; put it all in yaw */
        e[2] = 0.0;
        e[0] = (sb > 0 ? atan2(r[1], r[0]) : atan2(-r[1], r[0])) * DEG;
    }
}

void gelos_quat_mul(const double a[4], const double b[4], double o[4])
{
    double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    o[0] = w;
    o[1] = x;
    o[2] = y;
    o[3] = z;
}

void gelos_euler_to_quat(const double e[3], double q[4])
{
    double a = e[0] / DEG / 2, b = e[1] / DEG / 2, c = e[2] / DEG / 2;
    double qy[4] = {cos(a), 0, sin(a), 0};
    double qx[4] = {cos(b), sin(b), 0, 0};
    double qz[4] = {cos(c), 0, 0, sin(c)};
    double t[4];
    gelos_quat_mul(qy, qx, t);
    gelos_quat_mul(t, qz, q);
    if (q[0] < 0) {
        q[0] = -q[0];
        q[1] = -q[1];
        q[2] = -q[2];
        q[3] = -q[3];
    }
}

void gelos_quat_rotate(const double q[4], const double v[3], double out[3])
{
    double r[9];
    double x = v[0], y = v[1], z = v[2];
    gelos_quat_to_matrix(q, r);
    out[0] = r[0] * x + r[1] * y + r[2] * z;
    out[1] = r[3] * x + r[4] * y + r[5] * z;
    out[2] = r[6] * x + r[7] * y + r[8] * z;
}
