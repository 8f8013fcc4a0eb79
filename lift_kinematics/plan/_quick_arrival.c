/* arrival_times compiled: arrival._arrival_times_python's floats, case by case.
 *
 * lift_kinematics.plan.arrival._arrival_times_python is the reference, vectorised with numpy:
 * this loop does the same float operations in the same order for each case (the numpy forms
 * of lift_kinematics.plan.profile: planning_limits_array, family_constants_array,
 * stop_profile_array, displacement, at_a1_array, at_peak_array, piece_array, member_array,
 * member_vp_array; arrival's _points, _family_members, _newton, _summaries and
 * _turning_points; journey.journey_durations), so it returns the same durations, lowest and
 * highest positions to the bit (test/plan/test_arrival_compiled.py compares them).
 * numpy's maximum and minimum (NaN if either is, else the second operand on a tie) and fmax
 * (the other operand of a NaN) are spelled out, as np_maximum, np_minimum and np_fmax. (On a
 * tie of +0 and -0 numpy's fmax returns the first operand in arrays shorter than 16 and the
 * second in longer ones; the second is taken here. It only sums phase times, and a duration
 * from a moving state is > 0, so the sign of a zero term does not reach it.)
 *
 * What the reference vectorises over states and frames is computed here once per state, on
 * first use: the cases of one state that follow each other (a car's floors, with states of
 * shape (cars, 1) and targets of shape (floors,)) share its stop and, per frame (up; down,
 * the mirror image, for targets behind the stopping point), its points along the family,
 * each point's member and displacement evaluated only when a case's bisection reaches it,
 * its summary (phase times, turning points) when a case ends on it or cruises from it.
 * The Newton steps on a piece are move._solve_increasing's (the reference's vectorised
 * steps and its scalar fallback, solve_piece, end on the same floats): at most 100.
 *
 * It refuses nothing on its own: a case the reference would refuse (a state or target not
 * finite, limits that cannot be kept, a distance or a duration beyond float64) makes it return
 * -1 and the caller runs the reference, which raises its own error (or, for a journey from
 * rest so short that (d/2)/j is not a normal float, returns its result). A journey from rest
 * in condition C takes a cube root, numpy's in the reference (its SIMD one, which differs
 * from libm's cbrt in the last bit for about half of all arguments): the root's argument is
 * returned negated in the duration, for the caller to finish.
 *
 * Built with -ffp-contract=off (setup.py): no fused multiply-add may change a rounding.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

/* The limits' items, in the order arrival._limit_items lists them. */
enum {
    MAX_VELOCITY, MAX_ACCELERATION, MAX_JERK, SPEED_CHANGE_DISTANCE, FULL_SPEED_DISTANCE,
    FULL_ACCELERATION_DISTANCE, FULL_SPEED_TIME, JERK_TIME, EDGE_RTOL, TARGET_RTOL, LIMIT_ITEMS
};
/* profile.U, A1, A2, VP: the pieces by the variable solved for. */
enum { U, A1, A2, VP };
/* arrival._POINTS: at most this many points along the family. */
#define POINTS 8
/* move._solve_increasing: at most this many Newton steps. */
#define STEPS 100
/* From this many cases on, the loop runs without the GIL. */
#define GIL_FREE_CASES 1024

typedef struct {
    double a1, h1, a2, h2;
} Member;

/* What the duration and the extent of a member from (v0, a0) take (arrival._summaries'
 * rows): the phase times up to the cruise (s), the last phase's (s, summed twice, before
 * and after the hold) and the hold at -a2 (s); the displacements (m) to the local maximum
 * and minimum. */
typedef struct {
    double head, last, hold, rises, dips;
} Summary;

/* The points of one frame (a state, or its mirror image) along the family: arrival._points'
 * row. A point's member and displacement are computed on first use (bit i of ready), its
 * summary too (bit i of summarised): the cases that cruise share the last point's. */
typedef struct {
    double v0, a0, vn, k;
    int count;
    unsigned ready, summarised;
    double x[POINTS];
    int peak[POINTS]; /* 1: a peak point (a1 = a, x = vp), 0: an a1 point */
    Member member[POINTS];
    double moved[POINTS];
    Summary summary[POINTS];
} Frame;

/* What the cases of one state share. */
typedef struct {
    uint64_t v0_bits, a0_bits;
    int valid, refused, rest;
    double v0, a0, v, a;
    Member stop;
    double stop_distance;
    int stop_summarised;
    Summary stop_summary;
    int framed[2]; /* frame[i] tabulated */
    Frame frame[2];
} State;

typedef struct {
    double v, a, j, speed_change, full_speed, full_acceleration, full_speed_time, t_jerk;
    double edge_rtol, edge, target_rtol; /* edge: 1 + edge_rtol, profile._EDGE */
} Limits;

static inline double
np_maximum(double x, double y)
{
    return (x > y || isnan(x)) ? x : y;
}

static inline double
np_minimum(double x, double y)
{
    return (x < y || isnan(x)) ? x : y;
}

static inline double
np_fmax(double x, double y)
{
    return (x > y || isnan(y)) ? x : y;
}

/* numpy.spacing of x >= +0 (or NaN): the next float up, less x. */
static inline double
spacing(double x)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof x);
    bits++;
    double next;
    memcpy(&next, &bits, sizeof next);
    return next - x;
}

/* profile.displacement: the displacement (m) of member m from (v0, a0); given a direction d,
 * its derivative along d in *slope (peak_only: d's peak accelerations are None, as
 * member_vp_array gives them, and their terms are skipped). */
static inline double
displacement(double v0, double a0, double j, const Member *m, const Member *d, int peak_only,
             double *slope)
{
    double a1 = m->a1, h1 = m->h1, a2 = m->a2, h2 = m->h2;
    double t_a = (a1 - a0) / j;
    double v_a = v0 + 0.5 * t_a * (a0 + a1);
    double v_b = v_a + a1 * h1;
    double t_m = (a1 + a2) / j;
    double t_g = a2 / j;
    double v_f = 0.5 * a2 * t_g;
    double v_e = v_f + a2 * h2;
    double moved = (0.5 * t_a * (v0 + v_a) - j * t_a * t_a * t_a / 12.0
                    + 0.5 * h1 * (v_a + v_b) + 0.5 * t_m * (v_b + v_e)
                    + j * t_m * t_m * t_m / 12.0 + 0.5 * h2 * (v_e + v_f) + 0.5 * t_g * v_f
                    - j * t_g * t_g * t_g / 12.0);
    if (d == NULL) {
        return moved;
    }
    if (peak_only) {
        *slope = (v_b + 0.5 * t_m * a1) * d->h1 + (v_e + 0.5 * t_m * a2) * d->h2;
        return moved;
    }
    double shared = 0.5 * (v_b + v_e) / j + 0.25 * t_m * t_m;
    double d_a1 = (0.5 * (v0 + v_a + t_a * a1) / j - 0.25 * t_a * t_a
                   + h1 * (a1 / j + 0.5 * h1) + shared + 0.5 * t_m * (a1 / j + h1));
    double d_a2 = (shared + 0.5 * t_m * (a2 / j + h2) + h2 * (a2 / j + 0.5 * h2)
                   + 0.5 * (v_f + t_g * a2) / j - 0.25 * t_g * t_g);
    *slope = (d_a1 * d->a1 + (v_b + 0.5 * t_m * a1) * d->h1 + d_a2 * d->a2
              + (v_e + 0.5 * t_m * a2) * d->h2);
    return moved;
}

/* profile.at_a1_array. */
static Member
at_a1(double a1, double a, double j, double k)
{
    double squared = a1 * a1 - k;
    double a2 = sqrt(np_maximum(squared, 0.0));
    int held = a2 > a;
    Member m = {a1, 0.0, held ? a : a2,
                held ? np_maximum(squared / j / a - a / j, 0.0) : 0.0};
    return m;
}

/* profile.at_peak_array (with deceleration_array). */
static Member
at_peak(double vp, double a, double j, double k)
{
    double rate = vp * j;
    int limited = rate > a * a;
    Member m = {a, np_maximum((vp - (a * a - k) / j) / a, 0.0),
                limited ? a : sqrt(np_minimum(rate, a * a)), limited ? vp / a - a / j : 0.0};
    return m;
}

/* profile.member_array (kind U, A1, A2) and member_vp_array (VP): the member at x and its
 * derivative. */
static void
member_at(int kind, double x, double a, double j, double k, Member *m, Member *d)
{
    if (kind == VP) {
        double rate = 1.0 / a;
        *m = at_peak(x, a, j, k);
        d->a1 = d->a2 = 0.0; /* unused: displacement's peak_only */
        d->h1 = d->h2 = rate;
        return;
    }
    Member below = at_a1(x, a, j, k);
    double ratio = k / (x * x);
    double held = 2.0 * x / (j * a);
    if (kind == U) {
        m->a1 = 0.5 * (x + k / x);
        m->h1 = 0.0;
        m->a2 = np_maximum(0.5 * (x - k / x), 0.0);
        m->h2 = 0.0;
        d->a1 = 0.5 - 0.5 * ratio;
        d->h1 = 0.0;
        d->a2 = 0.5 + 0.5 * ratio;
        d->h2 = 0.0;
    }
    else if (kind == A1) {
        int a1_held = below.h2 > 0.0;
        *m = below;
        d->a1 = 1.0;
        d->h1 = 0.0;
        d->a2 = (a1_held || below.a2 <= 0.0) ? 0.0 : x / below.a2;
        d->h2 = a1_held ? held : 0.0;
    }
    else {
        m->a1 = a;
        m->h1 = np_maximum((x * x - a * a + k) / (j * a), 0.0);
        m->a2 = x;
        m->h2 = 0.0;
        d->a1 = 0.0;
        d->h1 = held;
        d->a2 = 1.0;
        d->h2 = 0.0;
    }
}

/* move.solve_piece (the reference's _newton with its scalar fallback): the member on the
 * piece kind from [lo, hi] (gaps f_lo < 0 <= f_hi) that moves distance m. */
static Member
solve_piece(int kind, double lo, double hi, double f_lo, double f_hi, double v0, double a0,
            double distance, double a, double j, double k)
{
    double x;
    if (kind == VP) { /* a quadratic in vp: from its root */
        double quadratic = 1.0 / a;
        double width = hi - lo;
        double slope = (f_hi - f_lo) / width - quadratic * width;
        x = lo - 2.0 * f_lo / (slope + sqrt(slope * slope - 4.0 * quadratic * f_lo));
    }
    else {
        x = lo - f_lo * (hi - lo) / (f_hi - f_lo);
    }
    Member m, d;
    for (int step_count = 0; step_count < STEPS; step_count++) {
        if (!(lo < x && x < hi)) {
            x = 0.5 * (lo + hi);
        }
        member_at(kind, x, a, j, k, &m, &d);
        double slope;
        double value = displacement(v0, a0, j, &m, &d, kind == VP, &slope);
        value -= distance;
        if (value < 0.0) {
            lo = x;
        }
        else if (value > 0.0) {
            hi = x;
        }
        else {
            return m;
        }
        double step = slope > 0.0 ? value / slope : INFINITY;
        if (fabs(step) <= 2.0 * spacing(fabs(x))
                || hi - lo <= 2.0 * spacing(np_maximum(fabs(lo), fabs(hi)))) {
            member_at(kind, np_minimum(np_maximum(x - step, lo), hi), a, j, k, &m, &d);
            return m;
        }
        x -= step;
    }
    member_at(kind, x, a, j, k, &m, &d);
    return m;
}

/* profile.family_constants_array of the frame's (v0, a0). */
static void
family_constants(Frame *f, double j, double edge_rtol)
{
    double v0 = f->v0, a0 = f->a0;
    double vn = v0 + 0.5 * a0 * fabs(a0) / j;
    if (fabs(vn) <= edge_rtol * (fabs(v0) + 0.5 * a0 * a0 / j)) {
        vn = 0.0;
    }
    double positive = np_maximum(a0, 0.0);
    f->vn = vn;
    f->k = positive * positive - j * vn;
}

/* arrival._points: the frame's points along the family (x and kind; members on first use). */
static void
tabulate(Frame *f, double v, double a, double j)
{
    double vn = f->vn, k = f->k;
    double a1_cruise = sqrt(np_maximum(k + j * v, 0.0));
    int has_low = (vn >= 0.0) || (k <= a * a);
    double a1_low = vn >= 0.0 ? f->a0 : sqrt(np_maximum(k, 0.0));
    int reaches_a = !has_low || (a1_cruise > a);
    double vp_low = has_low ? np_maximum((a * a - k) / j, 0.0) : 0.0;
    double a1_high = np_minimum(a, a1_cruise);
    double edge = sqrt(np_maximum(a * a + k, 0.0));
    double slope = a * a / j;
    double candidates[POINTS] = {np_minimum(a1_low, a1_high), -edge, 0.0, edge,
                                 np_maximum(a1_low, a1_high), np_minimum(vp_low, v), slope,
                                 np_maximum(vp_low, v)};
    int wide = a * a + k > 0.0;
    int used[POINTS] = {has_low, 0, 0, 0, has_low, reaches_a,
                        reaches_a && (vp_low < slope) && (slope < v), reaches_a};
    for (int i = 1; i < 4; i++) {
        used[i] = has_low && a1_low < candidates[i] && candidates[i] < a1_high
                  && (i == 2 || wide);
    }
    int count = 0;
    for (int i = 0; i < POINTS; i++) {
        if (used[i]) {
            f->x[count] = candidates[i];
            f->peak[count] = i >= 5;
            count++;
        }
    }
    f->count = count;
    f->ready = f->summarised = 0;
}

/* Point i's displacement (its member, f->member[i], computed with it). */
static double
moved(Frame *f, int i, double a, double j)
{
    if (!(f->ready & (1u << i))) {
        f->member[i] = f->peak[i] ? at_peak(f->x[i], a, j, f->k) : at_a1(f->x[i], a, j, f->k);
        f->moved[i] = displacement(f->v0, f->a0, j, &f->member[i], NULL, 0, NULL);
        f->ready |= 1u << i;
    }
    return f->moved[i];
}

/* arrival._family_members for one case, distance m in the frame beyond the stopping point:
 * its cruise time (s), and the point whose member it is, or -1 with the member in *found. */
static int
family_member(Frame *f, double distance, double v, double a, double j, double *cruise,
              Member *found)
{
    int last = f->count - 1;
    double gap_high = moved(f, last, a, j) - distance;
    if (gap_high < 0.0) { /* past the last point: cruise at v */
        *cruise = -gap_high / v;
        return last;
    }
    *cruise = 0.0;
    int bottom = 0, top = last;
    for (int i = 0; i < 3; i++) { /* bisection over at most 8 points */
        int middle = (bottom + top) / 2;
        if (top - bottom > 1) {
            if (moved(f, middle, a, j) >= distance) {
                top = middle;
            }
            else {
                bottom = middle;
            }
        }
    }
    double low = moved(f, bottom, a, j), high = moved(f, top, a, j);
    if (high == distance || low >= distance || f->peak[bottom] != f->peak[top]) {
        return low < distance ? top : bottom; /* a point itself */
    }
    /* profile.piece_array */
    double x_low = f->x[bottom], x_high = f->x[top], k = f->k;
    double middle = 0.5 * (x_low + x_high);
    int kind;
    if (f->peak[bottom]) {
        kind = middle * j < a * a ? A2 : VP;
    }
    else {
        kind = (k > 0.0 && x_low >= 0.0 && middle * middle - k < a * a) ? U : A1;
    }
    const Member *lm = &f->member[bottom], *hm = &f->member[top];
    double lo = kind == U ? lm->a1 + lm->a2 : kind == A2 ? lm->a2 : x_low;
    double hi = kind == U ? hm->a1 + hm->a2 : kind == A2 ? hm->a2 : x_high;
    *found = solve_piece(kind, lo, hi, low - distance, high - distance, f->v0, f->a0,
                         distance, a, j, k);
    return -1;
}

/* arrival._turning_points of one member from (v0, a0): the local maximum and minimum. */
static void
turning_points(double v0, double a0, double j, const Member *m, double *maximum,
               double *minimum)
{
    double a1 = m->a1, h1 = m->h1;
    double lowest_v = a0 < 0.0 ? v0 - 0.5 * a0 * a0 / j : v0;
    *maximum = *minimum = 0.0;
    if (!(a1 >= 0.0 && lowest_v < 0.0)) {
        return;
    }
    double root = sqrt(np_maximum(a0 * a0 - 2.0 * j * v0, 0.0));
    double t_down = 2.0 * v0 / (root - a0);
    if (a0 < 0.0 && v0 > 0.0) {
        *maximum = t_down * (v0 + t_down * (0.5 * a0 + j * t_down / 6.0));
    }
    double t_a = (a1 - a0) / j;
    double v_a = v0 + 0.5 * t_a * (a0 + a1);
    double v_b = v_a + a1 * h1;
    double t_first = np_minimum(a0 < 0.0 ? (root - a0) / j : -2.0 * v0 / (a0 + root), t_a);
    double first = t_first * (v0 + t_first * (0.5 * a0 + j * t_first / 6.0));
    double d_a = 0.5 * t_a * (v0 + v_a) - j * t_a * t_a * t_a / 12.0;
    double t_hold = -v_a / a1;
    double hold = d_a + t_hold * (v_a + 0.5 * a1 * t_hold);
    double root_b = sqrt(np_maximum(a1 * a1 + 2.0 * j * v_b, 0.0));
    double t_last = np_minimum(-2.0 * v_b / (a1 + root_b), a1 / j);
    double last = d_a + 0.5 * h1 * (v_a + v_b) + t_last * (
        v_b + t_last * (0.5 * a1 - j * t_last / 6.0));
    double found = v_a >= 0.0 ? first : v_b >= 0.0 ? hold : last;
    *minimum = isfinite(found) ? found : 0.0;
}

/* arrival._summaries of one member from (v0, a0). */
static void
summarise(double v0, double a0, double j, const Member *m, Summary *out)
{
    double a1 = m->a1, h1 = m->h1, a2 = m->a2, h2 = m->h2;
    int rising = a1 >= 0.0;
    double last = np_fmax(a2 / j, 0.0);
    double head = np_fmax((a1 - a0) / j, 0.0);
    head += np_fmax(rising ? h1 : (a1 + a2) / j, 0.0);
    head += np_fmax(rising ? a1 / j : h2, 0.0);
    head += rising ? 0.0 : last;
    out->head = head;
    out->last = rising ? last : 0.0;
    out->hold = rising ? np_fmax(h2, 0.0) : 0.0;
    turning_points(v0, a0, j, m, &out->rises, &out->dips);
}

/* The duration (s) as arrival._arrivals sums it: with a cruise (s) if moving. */
static inline double
duration_of(const Summary *s, int moving, double cruise)
{
    double duration = s->head;
    if (moving) {
        duration += cruise;
    }
    duration += s->last;
    duration += s->hold;
    duration += s->last;
    return duration;
}

/* Fill *s for (v0, a0): planning_limits_array's verdict and limits, the stop. */
static void
load_state(State *s, double v0, double a0, const Limits *lim)
{
    double j = lim->j;
    memcpy(&s->v0_bits, &v0, sizeof v0);
    memcpy(&s->a0_bits, &a0, sizeof a0);
    s->valid = 1;
    s->v0 = v0;
    s->a0 = a0;
    s->framed[0] = s->framed[1] = s->stop_summarised = 0;
    double vn = v0 + 0.5 * a0 * fabs(a0) / j;
    double speed = fabs(v0), reach = fabs(vn), grip = fabs(a0);
    s->refused = !isfinite(v0) || !isfinite(a0) || speed > lim->v * lim->edge
                 || grip > lim->a * lim->edge || reach > lim->v * lim->edge;
    s->v = np_maximum(lim->v, np_maximum(speed, reach));
    s->a = np_maximum(lim->a, grip);
    s->rest = v0 == 0.0 && a0 == 0.0;
    if (s->refused || s->rest) {
        return;
    }
    /* profile.stop_profile_array in the up frame */
    Frame *up = &s->frame[0];
    up->v0 = v0;
    up->a0 = a0;
    family_constants(up, j, lim->edge_rtol);
    double a = s->a, limit = a * a;
    int brake = up->vn >= 0.0;
    double negative = np_minimum(a0, 0.0);
    double vp = brake ? up->vn + negative * negative / j : 0.0;
    double rate = vp * j;
    int limited = rate > a * a;
    s->stop.a2 = limited ? a : sqrt(np_minimum(rate, a * a));
    s->stop.h2 = limited ? vp / a - a / j : 0.0;
    int held = !brake && up->k > limit;
    s->stop.a1 = brake ? a0 : held ? a : sqrt(np_minimum(np_maximum(up->k, 0.0), limit));
    s->stop.h1 = held ? (up->k - limit) / (j * a) : 0.0;
    s->stop_distance = displacement(v0, a0, j, &s->stop, NULL, 0, NULL);
}

/* journey.journey_durations of one distance d >= 0 (m). Condition C's T1 is numpy's cube
 * root of (d/2)/j: that ratio is returned negated (*left set) for the caller to finish; a
 * ratio below the normal floats (journey_durations takes the roots apart) returns NAN. */
static double
journey_duration(double d, const Limits *lim, int *left)
{
    double time = d - lim->speed_change;
    time /= lim->v;
    time += lim->full_speed_time;
    if (d < lim->full_speed) {
        if (d >= lim->full_acceleration) {
            double t = lim->t_jerk, a = lim->a;
            double t_const = np_maximum(
                2.0 * (d / a - 2.0 * t * t) / (3.0 * t + sqrt(t * t + 4.0 * d / a)), 0.0);
            time = 4.0 * t + 2.0 * t_const;
        }
        else if (d == 0.0) {
            time = 0.0; /* 4 * (cbrt(0) / cbrt(2 j)) */
        }
        else {
            double ratio = 0.5 * d / lim->j;
            *left = 1;
            time = ratio >= DBL_MIN ? -ratio : NAN;
        }
    }
    return time;
}

/* One case: writes its duration, lowest and highest position. Returns 0, 1 if its duration
 * is left to the caller (journey_duration), -1 if the reference must decide. */
static int
one_case(State *s, double p0, double v0, double a0, double target, const Limits *lim,
         double *out_duration, double *out_lowest, double *out_highest)
{
    uint64_t v_bits, a_bits;
    memcpy(&v_bits, &v0, sizeof v0);
    memcpy(&a_bits, &a0, sizeof a0);
    if (!s->valid || v_bits != s->v0_bits || a_bits != s->a0_bits) {
        load_state(s, v0, a0, lim);
    }
    double start = p0, distance = target - start;
    if (s->refused || !isfinite(p0) || !isfinite(target) || !isfinite(distance)) {
        return -1;
    }
    double j = lim->j, duration, rises = 0.0, dips = 0.0, sign = 1.0;
    int left = 0;
    if (s->rest) { /* Peters' journey: no turning point */
        duration = journey_duration(fabs(distance), lim, &left);
    }
    else {
        double reach = s->stop_distance;
        if (fabs(distance - reach) <= lim->target_rtol * np_maximum(
                np_maximum(fabs(start), fabs(target)), fabs(reach))) {
            if (!s->stop_summarised) {
                summarise(v0, a0, j, &s->stop, &s->stop_summary);
                s->stop_summarised = 1;
            }
            duration = duration_of(&s->stop_summary, 0, 0.0);
            rises = s->stop_summary.rises;
            dips = s->stop_summary.dips;
        }
        else {
            int behind = distance < reach;
            Frame *f = &s->frame[behind];
            if (!s->framed[behind]) {
                if (behind) {
                    f->v0 = -v0;
                    f->a0 = -a0;
                    family_constants(f, j, lim->edge_rtol);
                }
                tabulate(f, s->v, s->a, j);
                s->framed[behind] = 1;
            }
            double cruise;
            Member found;
            Summary solved;
            const Summary *summary = &solved;
            int point = family_member(f, behind ? -distance : distance, s->v, s->a, j, &cruise,
                                      &found);
            if (point < 0) {
                summarise(f->v0, f->a0, j, &found, &solved);
            }
            else {
                if (!(f->summarised & (1u << point))) {
                    summarise(f->v0, f->a0, j, &f->member[point], &f->summary[point]);
                    f->summarised |= 1u << point;
                }
                summary = &f->summary[point];
            }
            duration = duration_of(summary, 1, cruise);
            rises = summary->rises;
            dips = summary->dips;
            sign = behind ? -1.0 : 1.0;
        }
    }
    if (!isfinite(duration)) {
        return -1;
    }
    rises *= sign;
    rises += start;
    dips *= sign;
    dips += start;
    *out_duration = duration;
    *out_lowest = np_minimum(np_minimum(start, target), np_minimum(rises, dips));
    *out_highest = np_maximum(np_maximum(start, target), np_maximum(rises, dips));
    return left;
}

/* The cases in C order of the broadcast shape, each input read through its strides (0 where
 * broadcast). Returns how many durations are left to the caller, or -1. */
static Py_ssize_t
all_cases(char *const base[4], Py_ssize_t strides[][PyBUF_MAX_NDIM], const Py_ssize_t *shape,
          int ndim, Py_ssize_t n, const Limits *lim, double *out)
{
    State state;
    state.valid = 0;
    Py_ssize_t index[PyBUF_MAX_NDIM] = {0};
    const char *at[4] = {base[0], base[1], base[2], base[3]};
    Py_ssize_t left = 0;
    Py_ssize_t inner = ndim ? shape[ndim - 1] : 1;
    Py_ssize_t step[4];
    for (int i = 0; i < 4; i++) {
        step[i] = ndim ? strides[i][ndim - 1] : 0;
    }
    for (Py_ssize_t done = 0; done < n; ) {
        const char *p = at[0], *v = at[1], *a = at[2], *t = at[3];
        for (Py_ssize_t i = 0; i < inner; i++, done++) {
            int result = one_case(&state, *(const double *)p, *(const double *)v,
                                  *(const double *)a, *(const double *)t, lim, out + done,
                                  out + n + done, out + 2 * n + done);
            if (result < 0) {
                return -1;
            }
            left += result;
            p += step[0];
            v += step[1];
            a += step[2];
            t += step[3];
        }
        /* the next row: the odometer over the outer dimensions */
        for (int d = ndim - 2; d >= 0; d--) {
            if (++index[d] < shape[d]) {
                for (int i = 0; i < 4; i++) {
                    at[i] += strides[i][d];
                }
                break;
            }
            index[d] = 0;
            for (int i = 0; i < 4; i++) {
                at[i] -= strides[i][d] * (shape[d] - 1);
            }
        }
    }
    return left;
}

static PyObject *
arrivals(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    enum { POSITION, VELOCITY, ACCELERATION, TARGET, LIMITS, OUT, ARGS };
    static const char *names[] = {"position", "velocity", "acceleration", "target"};
    if (nargs != ARGS) {
        PyErr_Format(PyExc_TypeError, "arrivals expected %d arguments, got %zd", ARGS, nargs);
        return NULL;
    }
    if (!PyTuple_Check(args[LIMITS]) || PyTuple_GET_SIZE(args[LIMITS]) != LIMIT_ITEMS) {
        PyErr_Format(PyExc_TypeError, "arrivals: limits must be a tuple of %d floats",
                     LIMIT_ITEMS);
        return NULL;
    }
    double items[LIMIT_ITEMS];
    for (int i = 0; i < LIMIT_ITEMS; i++) {
        PyObject *item = PyTuple_GET_ITEM(args[LIMITS], i);
        if (!PyFloat_Check(item)) {
            PyErr_Format(PyExc_TypeError, "arrivals: limits must be a tuple of %d floats",
                         LIMIT_ITEMS);
            return NULL;
        }
        items[i] = PyFloat_AS_DOUBLE(item);
    }
    Limits lim = {items[MAX_VELOCITY], items[MAX_ACCELERATION], items[MAX_JERK],
                  items[SPEED_CHANGE_DISTANCE], items[FULL_SPEED_DISTANCE],
                  items[FULL_ACCELERATION_DISTANCE], items[FULL_SPEED_TIME], items[JERK_TIME],
                  items[EDGE_RTOL], 1.0 + items[EDGE_RTOL], items[TARGET_RTOL]};
    Py_buffer views[ARGS - 1]; /* the four inputs, then out */
    int held = 0;
    PyObject *result = NULL;
    Py_buffer *out = &views[4];
    for (; held < 5; held++) {
        PyObject *object = args[held < 4 ? held : OUT];
        int flags = held < 4 ? PyBUF_STRIDES | PyBUF_FORMAT
                             : PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE;
        if (PyObject_GetBuffer(object, &views[held], flags) < 0) {
            goto done;
        }
        const char *format = views[held].format;
        if (format[0] == '@' || format[0] == '=' || format[0] == '<') {
            format++;
        }
        if (views[held].itemsize != sizeof(double) || format[0] != 'd' || format[1] != '\0') {
            PyErr_Format(PyExc_TypeError, "arrivals: %s must hold float64",
                         held < 4 ? names[held] : "out");
            held++;
            goto done;
        }
    }
    if (out->ndim < 1 || out->shape[0] != 3) {
        PyErr_SetString(PyExc_ValueError, "arrivals: out must have the shape (3, *cases)");
        goto done;
    }
    if (out->ndim > PyBUF_MAX_NDIM) {
        PyErr_SetString(PyExc_ValueError, "arrivals: out has too many dimensions");
        goto done;
    }
    int ndim = out->ndim - 1;
    const Py_ssize_t *shape = out->shape + 1;
    Py_ssize_t n = 1;
    for (int d = 0; d < ndim; d++) {
        n *= shape[d];
    }
    Py_ssize_t strides[4][PyBUF_MAX_NDIM];
    char *base[4];
    for (int i = 0; i < 4; i++) {
        Py_buffer *view = &views[i];
        int offset = ndim - view->ndim;
        if (offset < 0) {
            PyErr_Format(PyExc_ValueError, "arrivals: %s has more dimensions than out",
                         names[i]);
            goto done;
        }
        base[i] = view->buf;
        for (int d = 0; d < ndim; d++) {
            Py_ssize_t size = d < offset ? 1 : view->shape[d - offset];
            if (size != shape[d] && size != 1) {
                PyErr_Format(PyExc_ValueError, "arrivals: %s does not broadcast to out",
                             names[i]);
                goto done;
            }
            strides[i][d] = size == 1 ? 0 : view->strides[d - offset];
        }
    }
    Py_ssize_t left;
    if (n == 0) {
        left = 0;
    }
    else if (n >= GIL_FREE_CASES) {
        Py_BEGIN_ALLOW_THREADS
        left = all_cases(base, strides, shape, ndim, n, &lim, out->buf);
        Py_END_ALLOW_THREADS
    }
    else {
        left = all_cases(base, strides, shape, ndim, n, &lim, out->buf);
    }
    result = PyLong_FromSsize_t(left);
done:
    while (held > 0) {
        PyBuffer_Release(&views[--held]);
    }
    return result;
}

PyDoc_STRVAR(arrivals_doc,
"arrivals($module, position, velocity, acceleration, target, limits, out, /)\n--\n\n"
"Write each case's duration (s), lowest and highest position (m) into out (3, *cases):\n"
"arrival._arrival_times_python's floats. The four inputs hold float64 and broadcast to\n"
"out.shape[1:]; limits is arrival._limit_items(limits). Returns how many durations are\n"
"left negated (-(d/2)/j of a journey from rest of d m in condition C: its duration is 4 times\n"
"numpy's cube root of that), or -1 where the reference must decide (it refuses a case).");

static PyMethodDef quick_arrival_methods[] = {
    {"arrivals", (PyCFunction)(void (*)(void))arrivals, METH_FASTCALL, arrivals_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef quick_arrival_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "lift_kinematics.plan._quick_arrival",
    .m_doc = "arrival_times compiled.",
    .m_size = -1,
    .m_methods = quick_arrival_methods,
};

PyMODINIT_FUNC
PyInit__quick_arrival(void)
{
    return PyModule_Create(&quick_arrival_module);
}
