/* The synthetic face: 33 markers, a 4-marker headband, and the latent
 * actions that deform the face.
 *
 * Positions are millimetres in the head frame of core/gelos_take.h (X to the
 * subject's left, Y up, Z forward) with the origin at the head centre —
 * between the ears at eye height — where the headband rigid body's pivot
 * was placed. The layout follows the usual facial-capture placement
 * (brows, lids, cheeks, nose, lips, jaw), dimensions of an adult male face.
 *
 * Actions (latent value 1 = the amplitude below):
 *  - smile, left and right (FACS AU6 + AU12): mouth corner 10 mm up, out and
 *    back; cheek raised 5 mm; lower lid pushed up ~3 mm, upper lid down
 *    ~1 mm (the Duchenne squint); nasolabial fold and upper lip follow.
 *  - jaw: a rotation about a hinge through the temporomandibular joints;
 *    latent 1 moves the lower lip 30 mm (down and back). Mandible markers
 *    rotate fully, the mouth corners, cheeks and upper lip by a share, so
 *    the skin stretches smoothly. The lips also round a little.
 *  - brow raise (AU1+2, 6 mm), brow lowering (AU4, 4 mm), lip stretch left
 *    and right (AU20, 5 mm), lip funnel (AU22, 4 mm forward), upper-lip raise
 *    (AU10, 4 mm).
 *  - blink: the upper lid moves towards the lower one (latent 1 = closed,
 *    90 % of the lid gap: the markers sit on skin and never touch).
 * Each linear action is a sum of smooth handles: a displacement direction
 * and amplitude at a point, falling off as a Gaussian of the distance, so
 * neighbouring markers move together as skin does.
 */
#include <math.h>
#include <string.h>

#include "synth_internal.h"

static const char *const face_names[GELOS_SYNTH_N_FACE] = {
    "ForeheadL",  "ForeheadR",    "BrowInnerL",   "BrowMidL",     "BrowOuterL",   "BrowInnerR",
    "BrowMidR",   "BrowOuterR",   "EyelidUpperL", "EyelidLowerL", "EyelidUpperR", "EyelidLowerR",
    "CheekboneL", "CheekboneR",   "NoseBridge",   "NoseTip",      "NostrilL",     "NostrilR",
    "CheekL",     "CheekR",       "NasolabialL",  "NasolabialR",  "LipUpperL",    "LipUpper",
    "LipUpperR",  "MouthCornerL", "MouthCornerR", "LipLowerL",    "LipLower",     "LipLowerR",
    "JawL",       "Chin",         "JawR"};

static const double face_neutral[GELOS_SYNTH_N_FACE][3] = {
    {24, 52, 90},   {-24, 52, 90},  {15, 24, 93},   {33, 28, 89},   {50, 23, 77},  {-15, 24, 93},
    {-33, 28, 89},  {-50, 23, 77},  {32, 9, 86},    {32, -3, 85},   {-32, 9, 86},  {-32, -3, 85},
    {54, -8, 73},   {-54, -8, 73},  {0, 6, 99},     {0, -26, 114},  {14, -36, 99}, {-14, -36, 99},
    {44, -30, 80},  {-44, -30, 80}, {25, -40, 93},  {-25, -40, 93}, {12, -50, 99}, {0, -48, 104},
    {-12, -50, 99}, {25, -57, 89},  {-25, -57, 89}, {11, -63, 98},  {0, -65, 101}, {-11, -63, 98},
    {46, -74, 66},  {0, -88, 95},   {-46, -74, 66}};

/* Headband: four markers on a band above the brows, deliberately
 * asymmetric so the rigid body's identity is unambiguous (as Motive asks). */
static const char *const band_names[GELOS_SYNTH_N_HEADBAND] = {"Head:Marker1", "Head:Marker2",
                                                               "Head:Marker3", "Head:Marker4"};
static const double band_pos[GELOS_SYNTH_N_HEADBAND][3] = {
    {-8, 76, 84}, {58, 70, 52}, {-60, 68, 48}, {30, 88, 70}};

const char *const *gelos_synth_face_marker_names(void)
{
    return face_names;
}
const double *gelos_synth_face_neutral(void)
{
    return &face_neutral[0][0];
}
const char *const *gelos_synth_headband_marker_names(void)
{
    return band_names;
}
const double *gelos_synth_headband_positions(void)
{
    return &band_pos[0][0];
}

enum {
    M_ForeheadL,
    M_ForeheadR,
    M_BrowInnerL,
    M_BrowMidL,
    M_BrowOuterL,
    M_BrowInnerR,
    M_BrowMidR,
    M_BrowOuterR,
    M_EyelidUpperL,
    M_EyelidLowerL,
    M_EyelidUpperR,
    M_EyelidLowerR,
    M_CheekboneL,
    M_CheekboneR,
    M_NoseBridge,
    M_NoseTip,
    M_NostrilL,
    M_NostrilR,
    M_CheekL,
    M_CheekR,
    M_NasolabialL,
    M_NasolabialR,
    M_LipUpperL,
    M_LipUpper,
    M_LipUpperR,
    M_MouthCornerL,
    M_MouthCornerR,
    M_LipLowerL,
    M_LipLower,
    M_LipLowerR,
    M_JawL,
    M_Chin,
    M_JawR
};

typedef struct handle {
    int action;
    double c[3];   /* centre, left side (mirrored when `mirror`) */
    double dir[3]; /* direction, left side */
    double amp;    /* mm at the centre */
    double sigma;  /* mm */
    int mirror;    /* 0: as given; 1: mirror image only; 2: both */
} handle;

static const handle handles[] = {
    /* smile, left; the right smile is the mirror image */
    {LAT_SMILE_L, {25, -57, 89}, {0.45, 0.82, -0.35}, 10.0, 13, 0},
    {LAT_SMILE_L, {42, -28, 80}, {0.15, 1.0, 0.35}, 5.0, 17, 0},
    {LAT_SMILE_L, {32, -3, 85}, {0.0, 1.0, 0.25}, 2.8, 7, 0},
    {LAT_SMILE_L, {32, 9, 86}, {0.0, -1.0, 0.0}, 1.2, 6, 0},
    {LAT_SMILE_L, {25, -40, 93}, {0.5, 0.7, 0.2}, 3.0, 9, 0},
    {LAT_SMILE_L, {12, -50, 99}, {0.5, 0.6, -0.6}, 2.5, 8, 0},
    {LAT_SMILE_L, {50, 23, 77}, {0.0, -1.0, 0.0}, 1.2, 10, 0},
    {LAT_SMILE_R, {25, -57, 89}, {0.45, 0.82, -0.35}, 10.0, 13, 1},
    {LAT_SMILE_R, {42, -28, 80}, {0.15, 1.0, 0.35}, 5.0, 17, 1},
    {LAT_SMILE_R, {32, -3, 85}, {0.0, 1.0, 0.25}, 2.8, 7, 1},
    {LAT_SMILE_R, {32, 9, 86}, {0.0, -1.0, 0.0}, 1.2, 6, 1},
    {LAT_SMILE_R, {25, -40, 93}, {0.5, 0.7, 0.2}, 3.0, 9, 1},
    {LAT_SMILE_R, {12, -50, 99}, {0.5, 0.6, -0.6}, 2.5, 8, 1},
    {LAT_SMILE_R, {50, 23, 77}, {0.0, -1.0, 0.0}, 1.2, 10, 1},
    /* jaw: lips round as the mouth opens (the rotation itself is below) */
    {LAT_JAW, {11, -63, 98}, {-1.0, 0.0, 0.2}, 2.0, 6, 2},
    {LAT_JAW, {25, -57, 89}, {-1.0, -0.2, 0.1}, 2.5, 6, 2},
    /* brows */
    {LAT_BROW_UP, {33, 28, 89}, {0.0, 1.0, 0.1}, 6.0, 22, 2},
    {LAT_BROW_DOWN, {15, 24, 93}, {-0.4, -1.0, 0.15}, 4.0, 12, 2},
    /* lip stretch */
    {LAT_STRETCH_L, {25, -57, 89}, {1.0, -0.25, -0.35}, 5.0, 11, 0},
    {LAT_STRETCH_R, {25, -57, 89}, {1.0, -0.25, -0.35}, 5.0, 11, 1},
    /* funnel */
    {LAT_FUNNEL, {0, -56, 101}, {0.0, 0.0, 1.0}, 4.0, 14, 0},
    {LAT_FUNNEL, {25, -57, 89}, {-1.0, 0.0, 0.3}, 3.0, 8, 2},
    /* upper-lip raise */
    {LAT_UPPERLIP, {0, -48, 104}, {0.0, 1.0, 0.2}, 4.0, 14, 0},
    /* nose wrinkle (AU9): nostrils and folds up, inner brows down */
    {LAT_NOSE, {14, -36, 99}, {0.2, 1.0, 0.1}, 4.0, 10, 2},
    {LAT_NOSE, {15, 24, 93}, {-0.2, -1.0, 0.0}, 2.0, 10, 2},
    /* chin raiser (AU17): chin and lower lip up and forward */
    {LAT_CHINRAISE, {0, -85, 95}, {0.0, 1.0, 0.5}, 5.0, 16, 0},
    /* lid tightener (AU7) */
    {LAT_LIDTIGHT, {32, -3, 85}, {0.0, 1.0, 0.0}, 2.5, 6, 2},
    {LAT_LIDTIGHT, {32, 9, 86}, {0.0, -1.0, 0.0}, 1.5, 6, 2},
    /* lip-corner depressor (AU15), left and right */
    {LAT_DEPRESS_L, {25, -57, 89}, {0.1, -1.0, 0.0}, 5.0, 10, 0},
    {LAT_DEPRESS_L, {46, -74, 66}, {0.0, -0.3, 0.3}, 1.5, 14, 0},
    {LAT_DEPRESS_R, {25, -57, 89}, {0.1, -1.0, 0.0}, 5.0, 10, 1},
    {LAT_DEPRESS_R, {46, -74, 66}, {0.0, -0.3, 0.3}, 1.5, 14, 1},
};

static void add_handle(synth_face_model *fm, const handle *h, int mirrored)
{
    double c[3], dir[3], nrm;
    int m, k;
    memcpy(c, h->c, sizeof c);
    memcpy(dir, h->dir, sizeof dir);
    if (mirrored) {
        c[0] = -c[0];
        dir[0] = -dir[0];
    }
    nrm = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (m = 0; m < GELOS_SYNTH_N_FACE; m++) {
        double d2 = 0, w;
        for (k = 0; k < 3; k++) {
            double e = face_neutral[m][k] - c[k];
            d2 += e * e;
        }
        w = h->amp * exp(-d2 / (2.0 * h->sigma * h->sigma)) / nrm;
        if (w < 1e-4)
            continue;
        for (k = 0; k < 3; k++)
            fm->field[h->action][m][k] += w * dir[k];
    }
}

void synth_face_model_init(synth_face_model *fm)
{
    size_t i;
    double r[2];
    memset(fm, 0, sizeof *fm);
    for (i = 0; i < sizeof handles / sizeof handles[0]; i++) {
        if (handles[i].mirror != 1)
            add_handle(fm, &handles[i], 0);
        if (handles[i].mirror != 0)
            add_handle(fm, &handles[i], 1);
    }
    /* Jaw hinge: the temporomandibular joints, 18 mm below eye level and
     * 8 mm in front of the head centre. */
    fm->jaw_axis[0] = 0;
    fm->jaw_axis[1] = -18;
    fm->jaw_axis[2] = 8;
    fm->jaw_w[M_LipLowerL] = fm->jaw_w[M_LipLower] = fm->jaw_w[M_LipLowerR] = 1.0;
    fm->jaw_w[M_Chin] = 1.0;
    fm->jaw_w[M_JawL] = fm->jaw_w[M_JawR] = 0.95;
    fm->jaw_w[M_MouthCornerL] = fm->jaw_w[M_MouthCornerR] = 0.45;
    fm->jaw_w[M_CheekL] = fm->jaw_w[M_CheekR] = 0.22;
    fm->jaw_w[M_NasolabialL] = fm->jaw_w[M_NasolabialR] = 0.12;
    fm->jaw_w[M_LipUpperL] = fm->jaw_w[M_LipUpperR] = 0.10;
    fm->jaw_w[M_LipUpper] = 0.08;
    fm->jaw_w[M_NostrilL] = fm->jaw_w[M_NostrilR] = 0.03;
    /* latent 1 = 30 mm of lower-lip travel along its arc */
    r[0] = face_neutral[M_LipLower][1] - fm->jaw_axis[1];
    r[1] = face_neutral[M_LipLower][2] - fm->jaw_axis[2];
    fm->jaw_rad_per_unit = 30.0 / sqrt(r[0] * r[0] + r[1] * r[1]);
}

void synth_face_pose(const synth_face_model *fm, const double *lat, const double offset[][3],
                     const double *jitter, double out[][3])
{
    int m, a, k;
    double phi = lat[LAT_JAW] * fm->jaw_rad_per_unit;
    double blink = synth_clamp(lat[LAT_BLINK], 0.0, 1.0);

    for (m = 0; m < GELOS_SYNTH_N_FACE; m++) {
        double p[3];
        for (k = 0; k < 3; k++)
            p[k] = face_neutral[m][k] + (offset ? offset[m][k] : 0.0) +
                   (jitter ? jitter[m * 3 + k] : 0.0);
        for (a = 0; a < LAT_COUNT; a++) {
            double v = lat[a];
            if (v == 0.0 || a == LAT_BLINK)
                continue;
            for (k = 0; k < 3; k++)
                p[k] += v * fm->field[a][m][k];
        }
        if (fm->jaw_w[m] > 0 && phi != 0.0) {
            /* rotation about the X axis through the hinge: positive opens */
            double ang = fm->jaw_w[m] * phi, cs = cos(ang), sn = sin(ang);
            double y = p[1] - fm->jaw_axis[1], z = p[2] - fm->jaw_axis[2];
            p[1] = fm->jaw_axis[1] + y * cs - z * sn;
            p[2] = fm->jaw_axis[2] + y * sn + z * cs;
        }
        memcpy(out[m], p, sizeof p);
    }
    if (blink > 0) {
        static const int up[2] = {M_EyelidUpperL, M_EyelidUpperR};
        static const int lo[2] = {M_EyelidLowerL, M_EyelidLowerR};
        int e;
        for (e = 0; e < 2; e++)
            for (k = 0; k < 3; k++)
                out[up[e]][k] += 0.9 * blink * (out[lo[e]][k] - out[up[e]][k]);
    }
}
