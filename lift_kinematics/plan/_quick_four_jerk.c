/* The four-jerk moves compiled (included by _quick_plan.c, whose helpers they use: Guard,
 * q_div, q_sqrt, py_min, py_max, half_phases, keep_phases, Phase, MOTION_PHASES, slot_item,
 * new_motion, plan_journey, clear_declined, EDGE, EDGE_RTOL, TARGET_RTOL: the Motion made as
 * the one-jerk plan makes it, its slots written in place, its phases packed).
 *
 * lift_kinematics.plan.four_jerk_moves is the reference: every function here is the twin of
 * the Python function it names, float operation by float operation in the Python's order
 * (test/plan/test_four_jerk_compiled.py and test_move_compiled.py compare them to the bit).
 * Two entry points:
 *
 * - four_jerk_root: move_member's root, the member's parameter (vp, or a1 while the car
 *   only eases its braking) where its displacement is `distance` (four_jerk_moves._root over
 *   the displacement of _member_vp or _member_a1), called by the Python plan;
 * - four_jerk_motion: plan_move and plan_stop with four jerks from a moving state, the
 *   whole of move._four_jerk_move (checked_fields, four_jerk_moves.plan and Motion), called
 *   by the compiled plan_move and plan_stop.
 *
 * Where the Python would raise (a state beyond the limits, a division by 0, the square root
 * of a negative number, a plan_journey error, a duration beyond float64) and for arguments
 * they do not take, both decline: the Python reference is called with the same arguments,
 * so its results and errors, messages included, are the answer there by construction. */
static PyObject *four_root_reference; /* four_jerk_moves._member_root_python */

enum { FR_V, FR_A, FR_B, FR_J1, FR_J2, FR_J3, FR_J4, FR_UP, FR_DOWN, FRAME_SIZE };
enum { SC_RISE, SC_FALL, SC_LIMIT, SC_K, SC_ROOT_K, SC_FLAT, SPEED_CHANGE_SIZE = 8 };
/* Template's fields: max_velocity, up, down, ... (four_jerks.Template) */
enum { TP_V, TP_UP, TP_DOWN, TEMPLATE_SIZE = 13 };

/* four_jerk_moves.Frame but b, which the plan does not read: of its SpeedChanges the up's k
 * and the down's items half_phases reads (RISE..FLAT_SPEED, read_speed_change). */
typedef struct {
    double v, a, j1, j2, j3, j4, up_k, down[FLAT_SPEED + 1];
} FourFrame;

/* A four_jerk_moves.Member: phases (T, J, A at start) forward and backward. */
typedef struct {
    double forward[4][3];
    int n_forward;
    double cruise, peak;
    double backward[3][3];
    int n_backward;
} FourMember;

/* four_jerk_moves._ease_velocity */
static double
ease_velocity(double v0, double a0, double j4, Guard *guard)
{
    double vn = v0 - q_div(0.5 * a0 * a0, j4, guard);
    return fabs(vn) <= EDGE_RTOL * (v0 + q_div(0.5 * a0 * a0, j4, guard)) ? 0.0 : vn;
}

/* four_jerk_moves._forward's displacement of n phases (T, J, A at start) from V = v. */
static double
four_forward(double v, const double (*phases)[3], int n)
{
    double moved = 0.0;
    for (int i = 0; i < n; i++) {
        double length = phases[i][0], jerk = phases[i][1], acceleration = phases[i][2];
        double end = v + length * (acceleration + 0.5 * jerk * length);
        moved += 0.5 * length * (v + end) - jerk * length * length * length / 12.0;
        v = end;
    }
    return moved;
}

/* four_jerk_moves._backward's displacement of n phases ending at rest. */
static double
four_backward(const double (*phases)[3], int n)
{
    double moved = 0.0, v = 0.0;
    for (int i = n - 1; i >= 0; i--) {
        double length = phases[i][0], jerk = phases[i][1], acceleration = phases[i][2];
        double end_a = acceleration + jerk * length;
        double start = v - 0.5 * length * (acceleration + end_a);
        moved += 0.5 * length * (start + v) - jerk * length * length * length / 12.0;
        v = start;
    }
    return moved;
}

static void
set_phase(double *phase, double length, double jerk, double acceleration)
{
    phase[0] = length;
    phase[1] = jerk;
    phase[2] = acceleration;
}

/* four_jerk_moves._reach: +j1, hold, -j2 from (v0, a0 >= 0) to (vp, 0), into out[3]. */
static void
four_reach(double v0, double a0, double vp, const FourFrame *fr, double (*out)[3],
           Guard *guard)
{
    double gain = vp - v0;
    double a1 = q_sqrt(py_max(q_div(gain + q_div(0.5 * a0 * a0, fr->j1, guard), fr->up_k,
                                    guard), 0.0), guard);
    double hold = 0.0;
    if (a1 >= fr->a) {
        a1 = fr->a;
        hold = py_max(q_div(gain - q_div(0.5 * (a1 * a1 - a0 * a0), fr->j1, guard)
                            - q_div(0.5 * a1 * a1, fr->j2, guard), a1, guard), 0.0);
    }
    a1 = py_max(a1, a0);
    set_phase(out[0], q_div(a1 - a0, fr->j1, guard), fr->j1, a0);
    set_phase(out[1], hold, 0.0, a1);
    set_phase(out[2], q_div(a1, fr->j2, guard), -fr->j2, a1);
}

/* four_jerk_moves._slow_down: -j3, hold, +j4 from (vp, 0) to rest, into out[3]. */
static void
four_slow_down(double vp, const FourFrame *fr, double (*out)[3], Guard *guard)
{
    double t[4];
    half_phases(fr->down, vp, q_sqrt(vp, guard), t, guard);
    set_phase(out[0], t[2], -fr->j3, 0.0);
    set_phase(out[1], t[1], 0.0, -t[3]);
    set_phase(out[2], t[0], fr->j4, -t[3]);
}

/* four_jerk_moves._brake: -j3, hold, +j4 from (v1, a1 <= 0), into out[3]. */
static void
four_brake(double v1, double a1, const FourFrame *fr, double (*out)[3], Guard *guard)
{
    double vq = py_max(v1 + q_div(0.5 * a1 * a1, fr->j3, guard), 0.0);
    double t[4];
    half_phases(fr->down, vq, q_sqrt(vq, guard), t, guard);
    double peak = py_max(t[3], -a1);
    set_phase(out[0], q_div(peak + a1, fr->j3, guard), -fr->j3, a1);
    set_phase(out[1], t[1], 0.0, -peak);
    set_phase(out[2], q_div(peak, fr->j4, guard), fr->j4, -peak);
}

/* four_jerk_moves._member_vp */
static FourMember
member_vp(double v0, double a0, double vp, const FourFrame *fr, Guard *guard)
{
    FourMember m = {.n_forward = 3, .cruise = 0.0, .peak = vp, .n_backward = 3};
    if (a0 < 0.0) {
        set_phase(m.forward[0], q_div(-a0, fr->j4, guard), fr->j4, a0);
        m.n_forward = 4;
        v0 = ease_velocity(v0, a0, fr->j4, guard);
        a0 = 0.0;
    }
    four_reach(v0, a0, vp, fr, &m.forward[m.n_forward - 3], guard);
    four_slow_down(vp, fr, m.backward, guard);
    return m;
}

/* four_jerk_moves._member_a1 */
static FourMember
member_a1(double v0, double a0, double a1, const FourFrame *fr, Guard *guard)
{
    FourMember m = {.n_forward = 1, .cruise = 0.0, .peak = -1.0, .n_backward = 3};
    set_phase(m.forward[0], q_div(a1 - a0, fr->j4, guard), fr->j4, a0);
    double v1 = a1 == 0.0 ? ease_velocity(v0, a0, fr->j4, guard)
                : py_max(v0 + q_div(0.5 * (a1 - a0), fr->j4, guard) * (a0 + a1), 0.0);
    four_brake(v1, a1, fr, m.backward, guard);
    return m;
}

/* four_jerk_moves.displacement */
static double
member_displacement(double v0, const FourMember *m)
{
    double moved = four_forward(v0, (const double (*)[3])m->forward, m->n_forward)
                   + four_backward((const double (*)[3])m->backward, m->n_backward);
    return m->cruise > 0.0 ? moved + m->cruise * m->peak : moved;
}

/* displacement(v0, _member_vp or _member_a1 (v0, a0, x, fr)) - distance */
static double
member_gap(int on_vp, double v0, double a0, double x, double distance, const FourFrame *fr,
           Guard *guard)
{
    FourMember m = on_vp ? member_vp(v0, a0, x, fr, guard) : member_a1(v0, a0, x, fr, guard);
    return member_displacement(v0, &m) - distance;
}

/* four_jerk_moves._root of the gap of `on_vp` (else a1) members. */
static double
four_root(int on_vp, double v0, double a0, double distance, double lo, double hi,
          double f_lo, double f_hi, const FourFrame *fr, Guard *guard)
{
    int kept = 0, slow = 0;
    double width = hi - lo, w_lo = f_lo, w_hi = f_hi;
    for (int i = 0; i < 2200 && !guard->fault; i++) {
        double x = lo - q_div(w_lo * (hi - lo), w_hi - w_lo, guard);
        if (slow >= 2 || !(lo < x && x < hi)) {
            x = 0.5 * (lo + hi);
            slow = 0;
            if (!(lo < x && x < hi)) {
                x = lo + 0.5 * (hi - lo);
                if (!(lo < x && x < hi)) {
                    return -f_lo <= f_hi ? lo : hi;
                }
            }
        }
        double value = member_gap(on_vp, v0, a0, x, distance, fr, guard);
        if (value == 0.0) {
            return x;
        }
        if (value < 0.0) {
            lo = x;
            f_lo = value;
            w_lo = value;
            w_hi = kept == -1 ? 0.5 * w_hi : f_hi;
            kept = -1;
        }
        else {
            hi = x;
            f_hi = value;
            w_hi = value;
            w_lo = kept == 1 ? 0.5 * w_lo : f_lo;
            kept = 1;
        }
        slow = hi - lo > 0.5 * width ? slow + 1 : 0;
        width = py_min(width, hi - lo);
    }
    return -f_lo <= f_hi ? lo : hi;
}

/* The SpeedChange `change`'s items that half_phases reads into half (RISE..FLAT_SPEED) and
 * its k into *k (k NULL: not read), or 0 if it is not a tuple of 8, those exact floats. */
static int
read_speed_change(PyObject *change, double *half, double *k)
{
    if (!PyTuple_Check(change) || PyTuple_GET_SIZE(change) != SPEED_CHANGE_SIZE
            || !holds_floats(((PyTupleObject *)change)->ob_item, SC_FLAT + 1, -1, -1)) {
        return 0;
    }
    double x[SC_FLAT + 1];
    for (int i = 0; i <= SC_FLAT; i++) {
        x[i] = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(change, i));
    }
    double items[FLAT_SPEED + 1] = {x[SC_RISE], x[SC_FALL], x[SC_LIMIT], x[SC_ROOT_K],
                                    x[SC_FLAT]};
    memcpy(half, items, sizeof items);
    if (k != NULL) {
        *k = x[SC_K];
    }
    return 1;
}

/* The Frame's floats, or 0 if it is not a tuple of 9 with SpeedChanges of exact floats. */
static int
four_frame(PyObject *frame, FourFrame *fr)
{
    if (!PyTuple_Check(frame) || PyTuple_GET_SIZE(frame) != FRAME_SIZE) {
        return 0;
    }
    PyObject *const *items = ((PyTupleObject *)frame)->ob_item;
    double up[FLAT_SPEED + 1]; /* (the plan reads only its k) */
    if (!holds_floats(items, FR_UP, -1, -1) || !read_speed_change(items[FR_UP], up, &fr->up_k)
            || !read_speed_change(items[FR_DOWN], fr->down, NULL)) {
        return 0;
    }
    fr->v = PyFloat_AS_DOUBLE(items[FR_V]); /* (not b: the plan does not read it) */
    fr->a = PyFloat_AS_DOUBLE(items[FR_A]);
    fr->j1 = PyFloat_AS_DOUBLE(items[FR_J1]);
    fr->j2 = PyFloat_AS_DOUBLE(items[FR_J2]);
    fr->j3 = PyFloat_AS_DOUBLE(items[FR_J3]);
    fr->j4 = PyFloat_AS_DOUBLE(items[FR_J4]);
    return 1;
}

static PyObject *
four_jerk_root(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    double x[7];
    FourFrame fr;
    if (four_root_reference == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "four_jerk_root: bind_four_jerk_root was not called");
        return NULL;
    }
    if (nargs != 9 || !PyBool_Check(args[0]) || !exact_floats(args, 1, 7, x)
            || !four_frame(args[8], &fr)) {
        return PyObject_Vectorcall(four_root_reference, args, nargs, NULL);
    }
    Guard guard = {0};
    double root = four_root(args[0] == Py_True, x[0], x[1], x[2], x[3], x[4], x[5], x[6], &fr,
                            &guard);
    if (guard.fault) {
        return PyObject_Vectorcall(four_root_reference, args, nargs, NULL);
    }
    return PyFloat_FromDouble(root);
}

static PyObject *
bind_four_jerk_root(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    if (nargs != 1 || !PyCallable_Check(args[0])) {
        PyErr_SetString(PyExc_TypeError, "bind_four_jerk_root takes one callable");
        return NULL;
    }
    Py_XSETREF(four_root_reference, Py_NewRef(args[0]));
    Py_RETURN_NONE;
}

PyDoc_STRVAR(four_jerk_root_doc,
"four_jerk_root(on_vp, v0, a0, distance, lo, hi, f_lo, f_hi, frame)\n--\n\n"
"Return the parameter in [lo, hi] (vp if on_vp, else a1) of the four-jerk member moving\n"
"distance m. lift_kinematics.plan.four_jerk_moves._member_root_python is the same function\n"
"in Python, the reference (called instead for other arguments and where it would raise).");

PyDoc_STRVAR(bind_four_jerk_root_doc,
"bind_four_jerk_root($module, reference, /)\n--\n\n"
"Give four_jerk_root the Python reference it falls back on.");

/* The limits of a four-jerk plan: LiftLimits._template's v, the up half's k and both
 * halves' items that half_phases reads (RISE..FLAT_SPEED). */
typedef struct {
    double v, up_k, up[FLAT_SPEED + 1], down[FLAT_SPEED + 1];
} FourLimits;

/* The template of `limits` (exact LiftLimits) if it has four jerks and holds floats, else 0. */
static int
four_limits(PyObject *limits, FourLimits *out)
{
    if (plan_move_types[2] == NULL || (PyObject *)Py_TYPE(limits) != plan_move_types[2]) {
        /* bind_plan_move was not called, or not LiftLimits */
        return 0;
    }
    PyObject *template = slot_item(limits, limit_offsets[L_TEMPLATE]); /* the limits hold it */
    if (template == NULL || !PyTuple_Check(template)
            || PyTuple_GET_SIZE(template) != TEMPLATE_SIZE) {
        return 0; /* None: one jerk (NULL: unset) */
    }
    PyObject *const *items = ((PyTupleObject *)template)->ob_item;
    if (!PyFloat_CheckExact(items[TP_V]) || !read_speed_change(items[TP_UP], out->up, &out->up_k)
            || !read_speed_change(items[TP_DOWN], out->down, NULL)) {
        return 0;
    }
    out->v = PyFloat_AS_DOUBLE(items[TP_V]);
    return 1;
}

/* SpeedChange.of(rise, fall, limit): its items that half_phases reads into half, its k
 * returned. */
static double
speed_change_of(double rise, double fall, double limit, double *half)
{
    double x = 1.0 / rise, y = 1.0 / fall; /* the limits' jerks are > 0 */
    double k = 0.5 * (x + y);
    double items[FLAT_SPEED + 1] = {rise, fall, limit, sqrt(k), limit * limit * k};
    memcpy(half, items, sizeof items);
    return k;
}

/* four_jerk_moves.frame of the travel-frame state, or 0 where it raises. */
static int
four_frame_of(double v0, double a0, const FourLimits *limits, int turned, FourFrame *fr)
{
    double v = limits->v, a = limits->up[LIMIT], b = limits->down[LIMIT];
    double j1 = limits->up[RISE], j2 = limits->up[FALL];
    double j3 = limits->down[FALL], j4 = limits->down[RISE];
    if (v0 > v * EDGE || a0 > (turned ? py_max(a, b) : a) * EDGE || -a0 > b * EDGE) {
        return 0;
    }
    double reach = a0 > 0.0 ? v0 + 0.5 * a0 * a0 / j2 : v0;
    if (reach > v * EDGE) {
        return 0;
    }
    double a_w = py_max(a, a0), b_w = py_max(b, -a0);
    double up[FLAT_SPEED + 1]; /* (the plan reads only its k) */
    *fr = (FourFrame){py_max(py_max(v, v0), reach), a_w, j1, j2, j3, j4, 0.0, {0.0}};
    fr->up_k = a_w == a ? limits->up_k : speed_change_of(j1, j2, a_w, up);
    if (b_w == b) {
        memcpy(fr->down, limits->down, sizeof fr->down);
    }
    else {
        speed_change_of(j4, j3, b_w, fr->down);
    }
    return 1;
}

/* four_jerk_moves.stop_member */
static FourMember
stop_member(double v0, double a0, const FourFrame *fr, Guard *guard)
{
    FourMember m = {.n_forward = 0, .cruise = 0.0, .peak = -1.0, .n_backward = 3};
    if (a0 >= 0.0) {
        double vn = v0 + q_div(0.5 * a0 * a0, fr->j2, guard);
        set_phase(m.forward[0], q_div(a0, fr->j2, guard), -fr->j2, a0);
        m.n_forward = 1;
        m.peak = vn;
        four_slow_down(vn, fr, m.backward, guard);
    }
    else if (ease_velocity(v0, a0, fr->j4, guard) == 0.0) { /* the final approach */
        set_phase(m.backward[0], q_div(-a0, fr->j4, guard), fr->j4, a0);
        m.n_backward = 1;
    }
    else {
        four_brake(v0, a0, fr, m.backward, guard);
    }
    return m;
}

/* four_jerk_moves.move_member */
static FourMember
four_move_member(double v0, double a0, double distance, double stop_distance,
                 const FourFrame *fr, Guard *guard)
{
    double low, gap_low;
    if (a0 < 0.0) {
        FourMember zero_a1 = member_a1(v0, a0, 0.0, fr, guard);
        double gap_zero = member_displacement(v0, &zero_a1) - distance;
        if (gap_zero >= 0.0) { /* the car only eases its braking: a1 in [a0, 0] */
            if (gap_zero == 0.0) {
                return member_a1(v0, a0, 0.0, fr, guard);
            }
            double a1 = four_root(0, v0, a0, distance, a0, 0.0, stop_distance - distance,
                                  gap_zero, fr, guard);
            return member_a1(v0, a0, a1, fr, guard);
        }
        low = ease_velocity(v0, a0, fr->j4, guard);
        gap_low = gap_zero;
    }
    else {
        low = v0 + q_div(0.5 * a0 * a0, fr->j2, guard);
        gap_low = stop_distance - distance;
    }
    FourMember top = member_vp(v0, a0, py_max(fr->v, low), fr, guard);
    double gap_top = member_displacement(v0, &top) - distance;
    if (gap_top <= 0.0) { /* full speed: cruise for the rest */
        top.cruise = q_div(-gap_top, top.peak, guard);
        return top;
    }
    return member_vp(v0, a0, four_root(1, v0, a0, distance, low, py_max(fr->v, low), gap_low,
                                       gap_top, fr, guard), fr, guard);
}

/* four_jerk_moves.motion_phases: the member's non-empty phases appended to phases[n..],
 * which holds `capacity`; the count, or -1 (nothing beyond capacity written) if they do not
 * fit. */
static int
member_phases(const FourMember *m, double sign, int then_more, Phase *phases, int n,
              int capacity)
{
    int first = n;
    if (n + m->n_forward + 1 + m->n_backward > capacity) {
        return -1;
    }
    for (int i = 0; i < m->n_forward; i++) {
        const double *p = m->forward[i];
        phases[n++] = (Phase){p[0], sign * p[1], sign * p[2], 1, 0, 0.0};
    }
    if (m->cruise > 0.0) {
        phases[n++] = (Phase){m->cruise, 0.0, 0.0, 1, 1, sign * m->peak};
    }
    for (int i = 0; i < m->n_backward; i++) {
        const double *p = m->backward[i];
        phases[n++] = (Phase){p[0], sign * p[1], sign * p[2], then_more, 0, 0.0};
    }
    return keep_phases(phases, first, n, !then_more); /* anchored unless a journey follows */
}

/* plan_journey(distance, limits) if it is a FourJerkJourney of floats (a new reference),
 * else NULL (with plan_journey's error, if it raised). */
static PyObject *
four_journey(PyObject *module, double distance, PyObject *limits)
{
    PyObject *d = PyFloat_FromDouble(distance);
    if (d == NULL) {
        return NULL;
    }
    PyObject *journey_args[2] = {d, limits};
    PyObject *journey = plan_journey(module, journey_args, 2, NULL);
    Py_DECREF(d);
    if (journey == NULL) {
        return NULL;
    }
    if ((PyObject *)Py_TYPE(journey) == plan_types[1]
            && PyTuple_GET_SIZE(journey) == FOUR_JOURNEY_SIZE) {
        PyObject *const *fields = ((PyTupleObject *)journey)->ob_item;
        PyObject *times = fields[3];
        if (PyFloat_CheckExact(fields[0]) && holds_floats(fields + 4, 3, -1, -1)
                && PyTuple_Check(times) && PyTuple_GET_SIZE(times) == PHASES
                && holds_floats(((PyTupleObject *)times)->ob_item, PHASES, -1, -1)) {
            return journey;
        }
    }
    Py_DECREF(journey);
    return NULL;
}

/* four_jerk_moves.journey_phases of a four_journey appended to phases[n..], which holds
 * `capacity`; the count, or -1 (nothing beyond capacity written) if they do not fit. */
static int
journey_phases(PyObject *journey, const FourLimits *fl, Phase *phases, int n, int capacity)
{
    if (n < 0) {
        return -1;
    }
    PyObject *const *fields = ((PyTupleObject *)journey)->ob_item;
    double t[PHASES];
    for (int i = 0; i < PHASES; i++) {
        t[i] = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(fields[3], i));
    }
    double sign = PyFloat_AS_DOUBLE(fields[0]) < 0.0 ? -1.0 : 1.0;
    double j1 = sign * fl->up[RISE], j2 = sign * fl->up[FALL];
    double j3 = sign * fl->down[FALL], j4 = sign * fl->down[RISE];
    double up = sign * PyFloat_AS_DOUBLE(fields[4]), down = sign * PyFloat_AS_DOUBLE(fields[5]);
    Phase all[PHASES] = {
        {t[0], j1, 0.0, 1, 1, 0.0}, {t[1], 0.0, up, 1, 0, 0.0}, {t[2], -j2, up, 1, 0, 0.0},
        {t[3], 0.0, 0.0, 1, 1, sign * PyFloat_AS_DOUBLE(fields[6])},
        {t[4], -j3, 0.0, 0, 0, 0.0}, {t[5], 0.0, -down, 0, 0, 0.0},
        {t[6], j4, -down, 0, 0, 0.0}};
    for (int i = 0; i < PHASES; i++) {
        if (all[i].length > 0.0) {
            if (n >= capacity) {
                return -1;
            }
            phases[n++] = all[i];
        }
    }
    return n;
}

/* four_jerk_moves.travel_sign */
static double
travel_sign(double v0, double a0)
{
    if (v0 != 0.0) {
        return copysign(1.0, v0);
    }
    return a0 < 0.0 ? -1.0 : 1.0;
}

/* four_jerk_moves.plan from (p0, v0, a0) to `target` (the stop if !has_target): its phases
 * into `phases`, which holds `capacity`, their count returned, the end position in *end; -1
 * where it raises or they would not fit (then nothing is written beyond capacity). */
static int
four_plan(PyObject *module, double p0, double v0, double a0, int has_target, double target,
          PyObject *limits, const FourLimits *fl, int turned, Phase *phases, int capacity,
          double *end)
{
    double sign = travel_sign(v0, a0);
    v0 = sign * v0;
    a0 = sign * a0;
    FourFrame fr;
    Guard guard = {0};
    if (!four_frame_of(v0, a0, fl, turned, &fr)) {
        return -1;
    }
    if (a0 < 0.0 && ease_velocity(v0, a0, fr.j4, &guard) < 0.0) { /* _turn, then the rest */
        double root = q_sqrt(py_max(a0 * a0 - 2.0 * fr.j4 * v0, 0.0), &guard);
        double length = py_min(q_div(2.0 * v0, root - a0, &guard), q_div(-a0, fr.j4, &guard));
        double turn[1][3] = {{length, fr.j4, a0}};
        double moved = four_forward(v0, (const double (*)[3])turn, 1);
        double a_turn = a0 + fr.j4 * length;
        if (guard.fault || capacity < 1) {
            return -1;
        }
        int n = four_plan(module, p0 + sign * moved, 0.0, sign * a_turn, has_target, target,
                          limits, fl, 1, phases + 1, capacity - 1, end);
        if (n < 0) {
            return -1;
        }
        if (n > 1) { /* from V = 0 exactly, chained forward: the turn is an extreme */
            phases[1].forward = 1;
            phases[1].has_exact = 1;
            phases[1].exact = 0.0;
        }
        phases[0] = (Phase){length, sign * fr.j4, sign * a0, 1, 0, 0.0};
        return n + 1;
    }
    FourMember stop = stop_member(v0, a0, &fr, &guard);
    double stop_distance = member_displacement(v0, &stop);
    *end = p0 + sign * stop_distance;
    if (guard.fault) {
        return -1;
    }
    if (!has_target) {
        return member_phases(&stop, sign, 0, phases, 0, capacity);
    }
    double distance = sign * (target - p0);
    if (fabs(distance - stop_distance) <= TARGET_RTOL * py_max(py_max(fabs(p0), fabs(target)),
                                                                 fabs(stop_distance))) {
        *end = target;
        return member_phases(&stop, sign, 0, phases, 0, capacity);
    }
    if (distance < stop_distance) { /* behind: the stop, then the journey from rest there */
        PyObject *journey = four_journey(module, target - *end, limits);
        if (journey == NULL) {
            return -1;
        }
        int n = journey_phases(journey, fl, phases,
                               member_phases(&stop, sign, 1, phases, 0, capacity), capacity);
        Py_DECREF(journey);
        *end = target;
        return n;
    }
    FourMember member = four_move_member(v0, a0, distance, stop_distance, &fr, &guard);
    *end = target;
    return guard.fault ? -1 : member_phases(&member, sign, 0, phases, 0, capacity);
}

/* move._four_jerk_journey_motion: the Motion of plan_journey(target - p0)'s phases, which
 * holds the journey; NULL (an error set if it is one to propagate) where it declines. */
static PyObject *
four_rest_motion(PyObject *module, PyObject *state, PyObject *target, PyObject *limits,
                 const FourLimits *fl, double distance)
{
    PyObject *journey = four_journey(module, distance, limits);
    if (journey == NULL) {
        clear_declined(); /* the reference raises it again, or another error propagates */
        return NULL;
    }
    Phase phases[PHASES];
    int n = journey_phases(journey, fl, phases, 0, PHASES);
    PyObject *motion = new_motion(state, target, limits, ((PyTupleObject *)journey)->ob_item[2],
                                  phases, n, journey);
    Py_DECREF(journey);
    return motion;
}

/* move._four_jerk_move of a MotionState of finite floats (their sum finite: checked_fields
 * keeps the state), a finite float target (NULL: plan_stop) and four-jerk LiftLimits: the
 * Motion; NULL with no error set where it declines, NULL with an error set on a failure of
 * memory. */
static PyObject *
four_jerk_motion(PyObject *module, PyObject *state, PyObject *target, PyObject *limits)
{
    FourLimits fl;
    double x[3];
    if (plan_move_types[0] == NULL || (PyObject *)Py_TYPE(state) != plan_move_types[0]
            || PyTuple_GET_SIZE(state) != 3
            || !exact_floats(((PyTupleObject *)state)->ob_item, 0, 3, x)
            || !isfinite(x[0] + x[1] + x[2]) || !four_limits(limits, &fl)) {
        return NULL;
    }
    double goal = 0.0;
    if (target != NULL) {
        if (!PyFloat_CheckExact(target)) {
            return NULL;
        }
        goal = PyFloat_AS_DOUBLE(target);
        if (!isfinite(goal) || !isfinite(goal - x[0])) {
            return NULL;
        }
        if (x[1] == 0.0 && x[2] == 0.0) { /* from rest: the journey */
            return four_rest_motion(module, state, target, limits, &fl, goal - x[0]);
        }
    }
    Phase phases[MOTION_PHASES];
    double end;
    int n = four_plan(module, x[0], x[1], x[2], target != NULL, goal, limits, &fl, 0, phases,
                      MOTION_PHASES, &end);
    if (n < 0) {
        clear_declined(); /* the reference raises it again, or another error propagates */
        return NULL;
    }
    PyObject *end_position = target != NULL ? Py_NewRef(target) : PyFloat_FromDouble(end);
    if (end_position == NULL) {
        return NULL;
    }
    PyObject *motion = new_motion(state, end_position, limits, Py_None, phases, n, NULL);
    Py_DECREF(end_position);
    return motion;
}
