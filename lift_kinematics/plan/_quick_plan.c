/* plan_journey's quick path, compiled: a condition-A journey from a float distance.
 *
 * lift_kinematics.plan.journey._full_speed_journey_python is the same function in Python and
 * the reference: both do the same float operations in the same order, so they return
 * equal Journeys to the bit (test/plan/test_quick_plan.py checks it). The same for four
 * jerks: four_jerk_journey and journey._four_jerk_journey_python, a FourJerkJourney of any
 * case from LiftLimits._quick_four_jerks (below full speed, the float operations of
 * four_jerks.Template.phases in the same order). This one exists for speed
 * only (issue 8: a plan as quick as one ruckig calculate): it builds the Journey without
 * tuple.__new__'s argument tuples, which cost over half of a Python plan.
 *
 * Built with -ffp-contract=off (setup.py): no fused multiply-add may change a rounding.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* LiftLimits._quick_full_speed: its length and the position of each item (kinematics.py). */
enum {
    FULL_SPEED, LONGEST, SPEED_CHANGE, VELOCITY, CONDITION, JERK_TIME, CONSTANT_TIME,
    PEAK_ACCELERATION, QUICK_SIZE
};
/* Journey's fields, in order: distance, limits, condition, jerk_time,
 * constant_acceleration_time, cruise_time, peak_acceleration, peak_velocity. */
#define JOURNEY_SIZE 8

/* LiftLimits._quick_four_jerks: its length and the position of each item (journey.py):
 * the full-speed journey's, then the template's thresholds and its two halves (each a
 * four_jerks.SpeedChange: rise and fall jerk, limit, sqrt(k), w, c, the quadratic's A B C),
 * then the strings of the cases below full speed. */
enum {
    FOUR_FULL_SPEED, FOUR_LONGEST, FOUR_SPEED_CHANGE, FOUR_VELOCITY, FOUR_CONDITION, FOUR_T1,
    FOUR_T2, FOUR_T3, FOUR_T5, FOUR_T6, FOUR_T7, FOUR_PEAK_ACCELERATION,
    FOUR_PEAK_DECELERATION, FOUR_CASE, FOUR_BOTH_FLAT_FROM, FOUR_BOTH_RAMPS_BELOW,
    FOUR_LOW_SPEED, FOUR_HIGH_SPEED, FOUR_UP, FOUR_DOWN = FOUR_UP + 9,
    FOUR_UP_FLAT_FIRST = FOUR_DOWN + 9, FOUR_CONDITION_B, FOUR_CONDITION_C,
    FOUR_CASE_BOTH_FLAT, FOUR_CASE_MIXED, FOUR_CASE_BOTH_RAMPS, FOUR_QUICK_SIZE
};
/* The items of a half, from FOUR_UP or FOUR_DOWN. */
enum { RISE, FALL, LIMIT, ROOT_K, FLAT_SPEED, RAMP, QUAD_A, QUAD_B, QUAD_C, HALF_SIZE };
/* four_jerks._MAX_STEPS: most steps of the mixed case's solver. */
#define MAX_STEPS 1100
/* sys.float_info.min */
#define SMALLEST_NORMAL 2.2250738585072014e-308
/* FourJerkJourney's fields, in order: distance, limits, condition, phase_times,
 * peak_acceleration, peak_deceleration, peak_velocity, case; phase_times has 7. */
#define FOUR_JOURNEY_SIZE 8
#define PHASES 7

static PyObject *quick_name; /* "_quick_full_speed", interned */
static PyObject *four_name;  /* "_quick_four_jerks", interned */
static PyObject *safe_type;  /* the last journey_type that tuple.__new__ accepted */
static PyObject *safe_four_type; /* the same for four_jerk_journey */
static PyObject *zero;           /* 0.0: the phases of zero length share it */

/* Return 0 if tuple.__new__ may make a journey_type (as tp_alloc does here), else -1 with
 * its TypeError: not a type, not a tuple, or a tuple type of its own layout (a struct
 * sequence such as time.struct_time would crash when freed). Checked once per type. */
static int
check_journey_type(PyObject *journey_type, PyObject **safe)
{
    if (journey_type == *safe) {
        return 0;
    }
    if (!PyType_Check(journey_type)
            || !PyType_IsSubtype((PyTypeObject *)journey_type, &PyTuple_Type)) {
        PyErr_SetString(PyExc_TypeError, "journey_type must be a subclass of tuple");
        return -1;
    }
    PyObject *probe = PyObject_CallMethod((PyObject *)&PyTuple_Type, "__new__", "O",
                                          journey_type);
    if (probe == NULL) {
        return -1;
    }
    Py_DECREF(probe);
    Py_XSETREF(*safe, Py_NewRef(journey_type));
    return 0;
}

/* Return 1 if every one of the `size` items of a quick tuple but the condition and the
 * `other` item (-1: none) is an exact float. */
static int
holds_floats(PyObject *const *quick, int size, int condition, int other)
{
    for (int i = 0; i < size; i++) {
        if (i != condition && i != other && !PyFloat_CheckExact(quick[i])) {
            return 0;
        }
    }
    return 1;
}

/* The journey of `distance` at `quick`'s limits if it takes the quick path, else None. */
static PyObject *
quick_journey(PyTypeObject *journey_type, PyObject *distance, PyObject *limits,
              PyObject *const *quick)
{
    double full_speed = PyFloat_AS_DOUBLE(quick[FULL_SPEED]);
    double longest = PyFloat_AS_DOUBLE(quick[LONGEST]);
    double d = PyFloat_AS_DOUBLE(distance);
    if (!(full_speed <= d && d <= longest)) { /* not upward on the quick path: downward? */
        d = 0.0 - d;
        if (!(full_speed <= d && d <= longest)) {
            Py_RETURN_NONE;
        }
    }
    PyObject *cruise = PyFloat_FromDouble(
        (d - PyFloat_AS_DOUBLE(quick[SPEED_CHANGE])) / PyFloat_AS_DOUBLE(quick[VELOCITY]));
    if (cruise == NULL) {
        return NULL;
    }
    PyObject *journey = journey_type->tp_alloc(journey_type, JOURNEY_SIZE);
    if (journey == NULL) {
        Py_DECREF(cruise);
        return NULL;
    }
    PyObject *fields[JOURNEY_SIZE] = {
        distance, limits, quick[CONDITION], quick[JERK_TIME], quick[CONSTANT_TIME], cruise,
        quick[PEAK_ACCELERATION], quick[VELOCITY]};
    for (int i = 0; i < JOURNEY_SIZE; i++) {
        if (fields[i] != cruise) { /* the new float's one reference goes to the journey */
            Py_INCREF(fields[i]);
        }
        PyTuple_SET_ITEM(journey, i, fields[i]);
    }
#if PY_VERSION_HEX >= 0x030E0000
    ((PyTupleObject *)journey)->ob_hash = -1; /* 3.14's hash cache: not computed yet */
#endif
    return journey;
}

/* What a quick path makes of a journey_type, a float distance, limits and their quick tuple. */
typedef PyObject *(*make_journey)(PyTypeObject *, PyObject *, PyObject *, PyObject *const *);

/* One quick path's call: check its 3 arguments (`function` names it in an error), read the
 * limits' quick tuple `attribute` (`size` items, the first `floats` of them exact floats
 * but `condition` and `other`), and `make` the journey; None where it declines. */
static PyObject *
quick_path(const char *function, PyObject *const *args, Py_ssize_t nargs, PyObject **safe,
           PyObject *attribute, Py_ssize_t size, int floats, int condition, int other,
           make_journey make)
{
    if (nargs != 3) {
        PyErr_Format(PyExc_TypeError, "%s takes 3 arguments (%zd given)", function, nargs);
        return NULL;
    }
    PyObject *journey_type = args[0], *distance = args[1], *limits = args[2];
    if (check_journey_type(journey_type, safe) < 0) {
        return NULL;
    }
    if (!PyFloat_CheckExact(distance)) {
        Py_RETURN_NONE;
    }
    PyObject *quick = PyObject_GetAttr(limits, attribute);
    if (quick == NULL) {
        if (!PyErr_ExceptionMatches(PyExc_AttributeError)) {
            return NULL;
        }
        PyErr_Clear(); /* not a LiftLimits: the full path says so */
        Py_RETURN_NONE;
    }
    PyObject *journey;
    if (PyTuple_CheckExact(quick) && PyTuple_GET_SIZE(quick) == size
            && holds_floats(((PyTupleObject *)quick)->ob_item, floats, condition, other)) {
        journey = make((PyTypeObject *)journey_type, distance, limits,
                       ((PyTupleObject *)quick)->ob_item);
    }
    else {
        journey = Py_NewRef(Py_None);
    }
    Py_DECREF(quick);
    return journey;
}

static PyObject *
full_speed_journey(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    return quick_path("full_speed_journey", args, nargs, &safe_type, quick_name, QUICK_SIZE,
                      QUICK_SIZE, CONDITION, -1, quick_journey);
}

/* Python's min(x, y) and max(x, y) of two floats: the first unless the second is beyond. */
static double
py_min(double x, double y)
{
    return y < x ? y : x;
}

static double
py_max(double x, double y)
{
    return y > x ? y : x;
}

/* four_jerks.SpeedChange.phases: rise, constant, fall (s) and peak |A| of a half to vp. */
static void
half_phases(const double *half, double vp, double s, double *out)
{
    double peak, constant;
    if (vp >= half[FLAT_SPEED]) {
        peak = half[LIMIT];
        constant = (vp - half[FLAT_SPEED]) / peak;
    }
    else {
        peak = py_min(s / half[ROOT_K], half[LIMIT]);
        constant = 0.0;
    }
    out[0] = peak / half[RISE];
    out[1] = constant;
    out[2] = peak / half[FALL];
    out[3] = peak;
}

/* four_jerks._mixed_residual: D(s^2) - d and its slope in s, flat and ramp halves. */
static double
mixed_residual(double s, double d, const double *flat, const double *ramp, double *slope)
{
    double a2 = flat[QUAD_A], a1 = flat[QUAD_B], a0 = flat[QUAD_C], c = ramp[RAMP];
    double s2 = s * s;
    if (slope != NULL) {
        *slope = (4.0 * a2 * s2 + 2.0 * a1) * s + 3.0 * c * s2;
    }
    return ((a2 * s2 + a1) * s2 + a0 + c * s2 * s) - d;
}

/* four_jerks._mixed_root: s in [lo, hi] of the mixed case, Newton's steps bracketed. */
static double
mixed_root(double d, const double *flat, const double *ramp, double lo, double hi)
{
    double s = py_min(py_max(cbrt(d / (flat[RAMP] + ramp[RAMP])), lo), hi);
    for (int i = 0; i < MAX_STEPS; i++) {
        double slope;
        double f = mixed_residual(s, d, flat, ramp, &slope);
        if (f == 0.0) {
            return s;
        }
        if (f > 0.0) {
            hi = s;
        }
        else {
            lo = s;
        }
        double step = s - f / slope;
        if (step == s) {
            return s;
        }
        if (!(lo < step && step < hi)) {
            step = 0.5 * (lo + hi);
            if (!(lo < step && step < hi)) {
                double f_lo = fabs(mixed_residual(lo, d, flat, ramp, NULL));
                return f_lo <= fabs(mixed_residual(hi, d, flat, ramp, NULL)) ? lo : hi;
            }
        }
        s = step;
    }
    return s;
}

/* A new FourJerkJourney of `distance`: its phase lengths `items` (7 new references), its
 * peaks (new references) and its other fields; NULL, every new reference released, if any
 * of them is NULL or an allocation fails. */
static PyObject *
new_four_jerk_journey(PyTypeObject *journey_type, PyObject *distance, PyObject *limits,
                      PyObject *condition, PyObject **items, PyObject *peak_up,
                      PyObject *peak_down, PyObject *peak_velocity, PyObject *case_name)
{
    int failed = peak_up == NULL || peak_down == NULL || peak_velocity == NULL;
    for (int i = 0; i < PHASES; i++) {
        failed |= items[i] == NULL;
    }
    PyObject *phases = failed ? NULL : PyTuple_New(PHASES);
    PyObject *journey = phases == NULL ? NULL
                        : journey_type->tp_alloc(journey_type, FOUR_JOURNEY_SIZE);
    if (journey == NULL) {
        Py_XDECREF(phases); /* still empty: its items are released below */
        for (int i = 0; i < PHASES; i++) {
            Py_XDECREF(items[i]);
        }
        Py_XDECREF(peak_up);
        Py_XDECREF(peak_down);
        Py_XDECREF(peak_velocity);
        return NULL;
    }
    for (int i = 0; i < PHASES; i++) {
        PyTuple_SET_ITEM(phases, i, items[i]);
    }
    PyObject *fields[FOUR_JOURNEY_SIZE] = {
        Py_NewRef(distance), Py_NewRef(limits), Py_NewRef(condition), phases, peak_up,
        peak_down, peak_velocity, Py_NewRef(case_name)};
    for (int i = 0; i < FOUR_JOURNEY_SIZE; i++) {
        PyTuple_SET_ITEM(journey, i, fields[i]);
    }
#if PY_VERSION_HEX >= 0x030E0000
    ((PyTupleObject *)journey)->ob_hash = -1; /* 3.14's hash cache: not computed yet */
#endif
    return journey;
}

/* A float object of x (a new reference): `held` or `other` itself if either holds x to the
 * bit (a float the limits hold already: no allocation), else a new float; NULL if that
 * fails. */
static PyObject *
float_of(double x, PyObject *held, PyObject *other)
{
    double h = PyFloat_AS_DOUBLE(held), o = PyFloat_AS_DOUBLE(other);
    if (memcmp(&x, &h, sizeof x) == 0) {
        return Py_NewRef(held);
    }
    if (memcmp(&x, &o, sizeof x) == 0) {
        return Py_NewRef(other);
    }
    return PyFloat_FromDouble(x);
}

/* The four-jerk journey of `distance` at `quick`'s limits if it takes the quick path:
 * full speed up to the longest quick distance, and every case below full speed. */
static PyObject *
quick_four_jerk_journey(PyTypeObject *journey_type, PyObject *distance, PyObject *limits,
                        PyObject *const *quick)
{
    double full_speed = PyFloat_AS_DOUBLE(quick[FOUR_FULL_SPEED]);
    double longest = PyFloat_AS_DOUBLE(quick[FOUR_LONGEST]);
    double d = fabs(PyFloat_AS_DOUBLE(distance));
    /* The full-speed journey's T1..T7, T4 a zero (a phase below full speed reuses them). */
    PyObject *held[PHASES] = {quick[FOUR_T1], quick[FOUR_T2], quick[FOUR_T3], zero,
                              quick[FOUR_T5], quick[FOUR_T6], quick[FOUR_T7]};
    if (full_speed <= d && d <= longest) {
        PyObject *items[PHASES];
        for (int i = 0; i < PHASES; i++) {
            items[i] = Py_NewRef(held[i]);
        }
        Py_SETREF(items[3], PyFloat_FromDouble(
            (d - PyFloat_AS_DOUBLE(quick[FOUR_SPEED_CHANGE]))
            / PyFloat_AS_DOUBLE(quick[FOUR_VELOCITY])));
        return new_four_jerk_journey(
            journey_type, distance, limits, quick[FOUR_CONDITION], items,
            Py_NewRef(quick[FOUR_PEAK_ACCELERATION]), Py_NewRef(quick[FOUR_PEAK_DECELERATION]),
            Py_NewRef(quick[FOUR_VELOCITY]), quick[FOUR_CASE]);
    }
    if (!(d < full_speed) /* NaN, or beyond the quick range: the full path */
            || !holds_floats(quick + FOUR_BOTH_FLAT_FROM,
                             FOUR_UP_FLAT_FIRST + 1 - FOUR_BOTH_FLAT_FROM, -1, -1)) {
        Py_RETURN_NONE;
    }
    double numbers[FOUR_UP_FLAT_FIRST + 1];
    for (int i = 0; i <= FOUR_UP_FLAT_FIRST; i++) {
        numbers[i] = i == FOUR_CONDITION || i == FOUR_CASE ? 0.0 : PyFloat_AS_DOUBLE(quick[i]);
    }
    const double *up = numbers + FOUR_UP, *down = numbers + FOUR_DOWN;
    double v = numbers[FOUR_VELOCITY];
    double low = numbers[FOUR_LOW_SPEED], high = numbers[FOUR_HIGH_SPEED];
    double vp, s;
    PyObject *condition, *case_name;
    if (d >= numbers[FOUR_BOTH_FLAT_FROM]) { /* Template.peak_speed, case by case */
        double c = d - (up[QUAD_C] + down[QUAD_C]);
        double a1 = up[QUAD_B] + down[QUAD_B];
        vp = 2.0 * c / (a1 + sqrt(a1 * a1 + 4.0 * (up[QUAD_A] + down[QUAD_A]) * c));
        vp = py_min(py_max(vp, high), v);
        s = sqrt(vp);
        condition = quick[FOUR_CONDITION_B];
        case_name = quick[FOUR_CASE_BOTH_FLAT];
    }
    else if (d >= numbers[FOUR_BOTH_RAMPS_BELOW]) {
        int up_flat = numbers[FOUR_UP_FLAT_FIRST] != 0.0;
        s = mixed_root(d, up_flat ? up : down, up_flat ? down : up, sqrt(low), sqrt(high));
        vp = py_min(py_max(s * s, low), high);
        condition = quick[FOUR_CONDITION_B];
        case_name = quick[FOUR_CASE_MIXED];
    }
    else {
        double ratio = d / (up[RAMP] + down[RAMP]);
        s = ratio >= SMALLEST_NORMAL ? cbrt(ratio) : cbrt(d) / cbrt(up[RAMP] + down[RAMP]);
        s = py_min(s, sqrt(low));
        vp = py_min(s * s, low);
        condition = quick[FOUR_CONDITION_C];
        case_name = quick[FOUR_CASE_BOTH_RAMPS];
    }
    double speed_up[4], slow_down[4];
    half_phases(up, vp, s, speed_up);
    half_phases(down, vp, s, slow_down);
    double lengths[PHASES] = {speed_up[0], speed_up[1], speed_up[2], 0.0, slow_down[2],
                              slow_down[1], slow_down[0]};
    PyObject *items[PHASES];
    for (int i = 0; i < PHASES; i++) {
        items[i] = float_of(lengths[i], held[i], zero);
    }
    return new_four_jerk_journey(
        journey_type, distance, limits, condition, items,
        float_of(speed_up[3], quick[FOUR_PEAK_ACCELERATION], zero),
        float_of(slow_down[3], quick[FOUR_PEAK_DECELERATION], zero),
        float_of(vp, quick[FOUR_VELOCITY], zero), case_name);
}

static PyObject *
four_jerk_journey(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    /* The items below full speed are checked where they are read. */
    return quick_path("four_jerk_journey", args, nargs, &safe_four_type, four_name,
                      FOUR_QUICK_SIZE, FOUR_CASE, FOUR_CONDITION, -1, quick_four_jerk_journey);
}

/* plan_journey's quick paths in one call: full_speed_journey's journey of journey_type, or,
 * where that declines, four_jerk_journey's of four_jerk_type. */
static PyObject *
rest_journey(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "rest_journey takes 4 arguments (%zd given)", nargs);
        return NULL;
    }
    PyObject *one[3] = {args[0], args[2], args[3]};
    PyObject *journey = full_speed_journey(module, one, 3);
    if (journey != Py_None) { /* a journey, or NULL with its error */
        return journey;
    }
    Py_DECREF(journey);
    PyObject *four[3] = {args[1], args[2], args[3]};
    return four_jerk_journey(module, four, 3);
}

/* plan_journey itself, compiled (bind_plan_journey gives it its types and reference): two
 * positional arguments that a quick path takes make the journey here, anything else calls
 * the reference, journey._plan_journey_python, with the same arguments. */
static PyObject *plan_types[2];  /* Journey, FourJerkJourney */
static PyObject *plan_reference; /* journey._plan_journey_python */

static PyObject *
plan_journey(PyObject *module, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames)
{
    if (plan_reference == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "plan_journey: bind_plan_journey was not called");
        return NULL;
    }
    if (nargs == 2 && kwnames == NULL) {
        PyObject *quick[4] = {plan_types[0], plan_types[1], args[0], args[1]};
        PyObject *journey = rest_journey(module, quick, 4);
        if (journey != Py_None) { /* a journey, or NULL with its error */
            return journey;
        }
        Py_DECREF(journey);
    }
    return PyObject_Vectorcall(plan_reference, args, nargs, kwnames);
}

static PyObject *
bind_plan_journey(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    if (nargs != 3) {
        PyErr_Format(PyExc_TypeError, "bind_plan_journey takes 3 arguments (%zd given)",
                     nargs);
        return NULL;
    }
    if (check_journey_type(args[0], &safe_type) < 0
            || check_journey_type(args[1], &safe_four_type) < 0) {
        return NULL;
    }
    if (!PyCallable_Check(args[2])) {
        PyErr_SetString(PyExc_TypeError, "reference must be callable");
        return NULL;
    }
    Py_XSETREF(plan_types[0], Py_NewRef(args[0]));
    Py_XSETREF(plan_types[1], Py_NewRef(args[1]));
    Py_XSETREF(plan_reference, Py_NewRef(args[2]));
    Py_RETURN_NONE;
}

PyDoc_STRVAR(plan_journey_doc,
"plan_journey(distance, limits)\n--\n\n"
"Plan the time-optimal journey of distance m (signed, up positive) under limits: a\n"
"Journey, or for four-jerk limits a FourJerkJourney. The compiled quick paths\n"
"(rest_journey), else lift_kinematics.plan.journey._plan_journey_python, the reference,\n"
"whose docstring says more (its errors: ValueError for a distance that is not finite or a\n"
"time that would overflow float64, TypeError for limits that are not a LiftLimits).");

PyDoc_STRVAR(bind_plan_journey_doc,
"bind_plan_journey($module, journey_type, four_jerk_type, reference, /)\n--\n\n"
"Give plan_journey its journey types and the Python reference it falls back on.");

PyDoc_STRVAR(rest_journey_doc,
"rest_journey($module, journey_type, four_jerk_type, distance, limits, /)\n--\n\n"
"full_speed_journey(journey_type, distance, limits), or where it is None\n"
"four_jerk_journey(four_jerk_type, distance, limits): plan_journey's quick paths in one\n"
"call. lift_kinematics.plan.journey._rest_journey_python is the same function in Python.");

PyDoc_STRVAR(four_jerk_journey_doc,
"four_jerk_journey($module, journey_type, distance, limits, /)\n--\n\n"
"Return the four-jerk journey_type of distance m at limits, or None.\n\n"
"None: distance is not a float, limits has no _quick_four_jerks, or |distance| is beyond\n"
"the quick path's range or NaN. lift_kinematics.plan.journey._four_jerk_journey_python is\n"
"the same function in Python.");

PyDoc_STRVAR(full_speed_journey_doc,
"full_speed_journey($module, journey_type, distance, limits, /)\n--\n\n"
"Return the condition-A journey_type of distance m at limits, or None if it is not one.\n\n"
"None: distance is not a float, limits has no _quick_full_speed, or |distance| is outside\n"
"the quick path's range. lift_kinematics.plan.journey._full_speed_journey_python is the same\n"
"function in Python.");

/* Journey.sample compiled: journey._sample_python's arithmetic, sample by sample.
 *
 * Per sample: the jerk of the last phase boundary <= t, and the piece of the last start <= t
 * (numpy.searchsorted(..., side='right') - 1, the unsorted path's look-up; numpy's take(-1)
 * below every start), then u = (p*t + r) + q and A, V, D by Horner, constant term last: the
 * operations of journey._evaluate_piece in its order (its sorted path's u = t + q and
 * (r - t) + q, with p = +-1 and r = 0 for p > 0, are the same floats). The boundaries and
 * starts together cut the time line into segments on which both look-ups are constant: one
 * search a sample finds its segment, and a run of times in the same segment (sorted times:
 * all of a segment's) is evaluated with that segment's constants in one tight loop; other
 * times two at a time in the lanes of SSE2 (the same operations, each lane its segment's;
 * a build without SSE2, not x86-64, evaluates them one by one with the same loop).
 */
static int
get_doubles(PyObject *object, Py_buffer *view, int writable, const char *name)
{
    if (PyObject_GetBuffer(object, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT
                           | (writable ? PyBUF_WRITABLE : 0)) < 0) {
        return -1;
    }
    const char *format = view->format;
    if (format[0] == '@' || format[0] == '=' || format[0] == '<') {
        format++;
    }
    if (view->itemsize != sizeof(double) || format[0] != 'd' || format[1] != '\0') {
        PyErr_Format(PyExc_TypeError, "sample: %s must hold float64", name);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* How many of the n non-decreasing values are <= t (numpy.searchsorted side='right'). */
static inline Py_ssize_t
count_at_or_below(const double *values, Py_ssize_t n, double t)
{
    if (n == 0) {
        return 0;
    }
    const double *base = values;
    while (n > 1) { /* branch-free: unsorted times make the branch a coin toss */
        Py_ssize_t half = n / 2;
        base = base[half] <= t ? base + half : base;
        n -= half;
    }
    return (base - values) + (*base <= t);
}

static int
non_decreasing(const double *values, Py_ssize_t n)
{
    for (Py_ssize_t i = 0; i < n; i++) {
        if (isnan(values[i]) || (i > 0 && !(values[i - 1] <= values[i]))) {
            return 0;
        }
    }
    return 1;
}

#ifdef __SSE2__ /* baseline x86-64: the unsorted samples two at a time */
#include <emmintrin.h>
#endif

/* Above this many samples the loop runs without the GIL. */
#define SAMPLE_GIL_FREE 4096
#define PIECE_SIZE 12

/* One segment: times in [start, end) share the jerk and the piece's coefficients. In this
 * order, so that the unsorted loop loads c[2i], c[2i + 1] (and jerk, start) as one pair. */
typedef struct {
    double c[PIECE_SIZE], jerk, start, end;
} Segment;

/* segments[0] is below every value (and NaN's); segments[s + 1] starts at the s-th value of
 * boundaries and starts merged. Returns how many (n_boundaries + n_pieces + 1). */
static Py_ssize_t
make_segments(const double *boundaries, Py_ssize_t n_boundaries, const double *jerks,
              const double *starts, Py_ssize_t n_pieces, const double *pieces,
              Segment *segments, double *cuts)
{
    Py_ssize_t ib = 0, is = 0, n = 0;
    while (ib < n_boundaries || is < n_pieces) {
        cuts[n++] = is == n_pieces || (ib < n_boundaries && boundaries[ib] <= starts[is])
                        ? boundaries[ib++] : starts[is++];
    }
    for (Py_ssize_t s = 0; s <= n; s++) {
        Segment *segment = &segments[s];
        segment->start = s == 0 ? -INFINITY : cuts[s - 1];
        segment->end = s == n ? INFINITY : cuts[s];
        /* below every cut: no boundary and no start <= t */
        Py_ssize_t phase = s == 0 ? 0 : count_at_or_below(boundaries, n_boundaries,
                                                          segment->start);
        Py_ssize_t k = s == 0 ? -1 : count_at_or_below(starts, n_pieces, segment->start) - 1;
        segment->jerk = jerks[phase];
        memcpy(segment->c, pieces + (k < 0 ? n_pieces - 1 : k) * PIECE_SIZE,
               sizeof segment->c);
    }
    return n + 1;
}

/* Writes samples i0..i1-1 of one segment (a loop gcc vectorises). */
static void
sample_run(const double *restrict t, Py_ssize_t i0, Py_ssize_t i1, const Segment *segment,
           double *restrict jerk, double *restrict acc, double *restrict vel,
           double *restrict pos)
{
    const double *c = segment->c;
    const double p = c[0], r = c[1], q = c[2], a0 = c[3], a1 = c[4], v0 = c[5], v1 = c[6];
    const double v2 = c[7], d0 = c[8], d1 = c[9], d2 = c[10], d3 = c[11], j = segment->jerk;
    for (Py_ssize_t i = i0; i < i1; i++) {
        double u = t[i] * p;
        u += r;
        u += q;
        jerk[i] = j;
        acc[i] = u * a1 + a0;
        vel[i] = (u * v2 + v1) * u + v0;
        pos[i] = ((u * d3 + d2) * u + d1) * u + d0;
    }
}

/* Finds a time's segment, count_at_or_below(cuts, n, t), on a uniform grid of buckets over
 * [lo, hi) (the finite cuts). b(x) = (x - lo) * scale, clipped, never decreases in x, so a cut
 * with b(cut) < b(t) is <= t and one with b(cut) > b(t) is > t: a bucket's count starts at
 * the cuts of the buckets before it, and the one cut in it (if any) decides by a compare.
 * A bucket holding two cuts or more, and times off the grid, are searched. */
#define BUCKETS 1024
typedef struct {
    const double *cuts;
    Py_ssize_t n;
    double lo, hi, scale;
    Py_ssize_t before[BUCKETS]; /* cuts in earlier buckets (or below lo) */
    double inside[BUCKETS];     /* the bucket's one cut, inf for none, NaN for several */
} Locator;

static inline Py_ssize_t
bucket_of(const Locator *locator, double t)
{
    Py_ssize_t b = (Py_ssize_t)((t - locator->lo) * locator->scale);
    return b < BUCKETS ? b : BUCKETS - 1;
}

static void
make_locator(Locator *locator, const double *cuts, Py_ssize_t n)
{
    locator->cuts = cuts;
    locator->n = n;
    Py_ssize_t first = 0;
    while (first < n && !isfinite(cuts[first])) {
        first++;
    }
    double lo = first < n ? cuts[first] : 0.0, hi = n > 0 ? cuts[n - 1] : 0.0;
    double width = hi - lo, scale = BUCKETS / width;
    if (!(isfinite(hi) && width > 0.0 && isfinite(width) && isfinite(scale))) {
        lo = hi = scale = 0.0; /* no grid: every time is searched */
    }
    locator->lo = lo;
    locator->hi = hi;
    locator->scale = scale;
    Py_ssize_t counts[BUCKETS] = {0}, below = 0;
    for (int b = 0; b < BUCKETS; b++) {
        locator->inside[b] = INFINITY;
    }
    for (Py_ssize_t m = 0; m < n; m++) {
        double cut = cuts[m];
        if (cut < lo) {
            below++;
        }
        else if (cut < hi) {
            Py_ssize_t b = bucket_of(locator, cut);
            locator->inside[b] = counts[b]++ ? NAN : cut;
        }
    }
    for (int b = 0; b < BUCKETS; b++) {
        locator->before[b] = below;
        below += counts[b];
    }
}

/* The segment of t; counts t in *bad if it is not finite (a time on the grid is). */
static inline Py_ssize_t
locate(const Locator *locator, double t, Py_ssize_t *bad)
{
    if (locator->lo <= t && t < locator->hi) {
        Py_ssize_t b = bucket_of(locator, t);
        double inside = locator->inside[b];
        if (inside == inside) { /* not NaN: at most one cut in the bucket */
            return locator->before[b] + (inside <= t);
        }
    }
    *bad += !isfinite(t);
    return count_at_or_below(locator->cuts, locator->n, t); /* NaN too */
}

/* Samples per block: a block of times in order goes by runs, any other sample by sample. */
#define BLOCK 256

static Py_ssize_t
sample_loop(const double *t, Py_ssize_t n, const Segment *segments, const double *cuts,
            Py_ssize_t n_cuts, double *out)
{
    double *jerk = out, *acc = out + n, *vel = out + 2 * n, *pos = out + 3 * n;
    Locator *locator = malloc(sizeof(Locator));
    if (locator == NULL) {
        return -1;
    }
    make_locator(locator, cuts, n_cuts);
    Py_ssize_t bad = 0;
    for (Py_ssize_t from = 0; from < n; from += BLOCK) {
        Py_ssize_t to = from + BLOCK < n ? from + BLOCK : n;
        int in_order = 1;
        for (Py_ssize_t i = from + 1; i < to && in_order; i++) { /* unsorted: out at once */
            in_order = t[i - 1] <= t[i];
        }
        if (in_order) { /* runs of times in one segment each */
            for (Py_ssize_t i = from; i < to;) {
                const Segment *segment = &segments[locate(locator, t[i], &bad)];
                double start = segment->start, end = segment->end;
                Py_ssize_t stop = i + 1;
                while (stop < to && t[stop] < end) { /* in order: t[stop] >= t[i] >= start */
                    stop++;
                }
                /* The run's later times lie in [start, end), end <= inf: finite unless
                 * start = -inf. */
                for (Py_ssize_t k = i + 1; start == -INFINITY && k < stop; k++) {
                    bad += !isfinite(t[k]);
                }
                sample_run(t, i, stop, segment, jerk, acc, vel, pos);
                i = stop;
            }
            continue;
        }
        Py_ssize_t which[BLOCK];
        for (Py_ssize_t i = from; i < to; i++) {
            which[i - from] = locate(locator, t[i], &bad);
        }
        Py_ssize_t i = from;
#ifdef __SSE2__
        for (; i + 1 < to; i += 2) { /* two samples a step, in the lanes of SSE2 */
            const double *first = segments[which[i - from]].c;
            const double *second = segments[which[i + 1 - from]].c;
            __m128d lane[PIECE_SIZE + 2]; /* c[0], ..., c[11], jerk, start of both */
            for (int k = 0; k < PIECE_SIZE + 2; k += 2) {
                __m128d one = _mm_loadu_pd(first + k), other = _mm_loadu_pd(second + k);
                lane[k] = _mm_unpacklo_pd(one, other);
                lane[k + 1] = _mm_unpackhi_pd(one, other);
            }
            __m128d u = _mm_mul_pd(_mm_loadu_pd(t + i), lane[0]);
            u = _mm_add_pd(u, lane[1]);
            u = _mm_add_pd(u, lane[2]);
            _mm_storeu_pd(jerk + i, lane[PIECE_SIZE]);
            _mm_storeu_pd(acc + i, _mm_add_pd(_mm_mul_pd(u, lane[4]), lane[3]));
            __m128d v = _mm_add_pd(_mm_mul_pd(u, lane[7]), lane[6]);
            _mm_storeu_pd(vel + i, _mm_add_pd(_mm_mul_pd(v, u), lane[5]));
            __m128d d = _mm_add_pd(_mm_mul_pd(u, lane[11]), lane[10]);
            d = _mm_add_pd(_mm_mul_pd(d, u), lane[9]);
            _mm_storeu_pd(pos + i, _mm_add_pd(_mm_mul_pd(d, u), lane[8]));
        }
#endif
        for (; i < to; i++) { /* the last of an odd block (without SSE2: every sample) */
            sample_run(t, i, i + 1, &segments[which[i - from]], jerk, acc, vel, pos);
        }
    }
    free(locator);
    return bad;
}

static PyObject *
sample(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    static const char *names[] = {"times", "boundaries", "jerks", "starts", "pieces", "out"};
    enum { TIMES, BOUNDARIES, JERKS, STARTS, PIECES, OUT, ARGS };
    if (nargs != ARGS) {
        PyErr_Format(PyExc_TypeError, "sample expected %d arguments, got %zd", ARGS, nargs);
        return NULL;
    }
    Py_buffer views[ARGS];
    int held = 0;
    PyObject *result = NULL;
    for (; held < ARGS; held++) {
        if (get_doubles(args[held], &views[held], held == OUT, names[held]) < 0) {
            goto done;
        }
    }
    Py_ssize_t n = views[TIMES].len / 8, n_boundaries = views[BOUNDARIES].len / 8;
    Py_ssize_t n_pieces = views[STARTS].len / 8;
    if (views[JERKS].len / 8 != n_boundaries + 1 || n_pieces < 1
            || views[PIECES].len / 8 != PIECE_SIZE * n_pieces || views[OUT].len / 8 != 4 * n) {
        PyErr_SetString(PyExc_ValueError,
                        "sample: needs jerks = boundaries + 1, pieces = 12 x starts >= 1, "
                        "out = 4 x times");
        goto done;
    }
    const double *boundaries = views[BOUNDARIES].buf, *starts = views[STARTS].buf;
    if (!non_decreasing(boundaries, n_boundaries) || !non_decreasing(starts, n_pieces)) {
        PyErr_SetString(PyExc_ValueError, "sample: boundaries and starts must not decrease (nor be NaN)");
        goto done;
    }
    Py_ssize_t n_cuts = n_boundaries + n_pieces;
    Segment *segments = PyMem_Malloc((n_cuts + 1) * sizeof(Segment));
    double *cuts = PyMem_Malloc(n_cuts * sizeof(double));
    if (segments == NULL || cuts == NULL) {
        PyMem_Free(segments);
        PyMem_Free(cuts);
        PyErr_NoMemory();
        goto done;
    }
    make_segments(boundaries, n_boundaries, views[JERKS].buf, starts, n_pieces,
                  views[PIECES].buf, segments, cuts);
    Py_ssize_t bad;
    if (n > SAMPLE_GIL_FREE) {
        Py_BEGIN_ALLOW_THREADS
        bad = sample_loop(views[TIMES].buf, n, segments, cuts, n_cuts, views[OUT].buf);
        Py_END_ALLOW_THREADS
    }
    else {
        bad = sample_loop(views[TIMES].buf, n, segments, cuts, n_cuts, views[OUT].buf);
    }
    PyMem_Free(segments);
    PyMem_Free(cuts);
    if (bad < 0) {
        PyErr_NoMemory();
        goto done;
    }
    if (bad) {
        PyErr_SetString(PyExc_ValueError, "sample times must be finite");
        goto done;
    }
    result = Py_NewRef(Py_None);
done:
    while (held > 0) {
        PyBuffer_Release(&views[--held]);
    }
    return result;
}

PyDoc_STRVAR(sample_doc,
"sample($module, times, boundaries, jerks, starts, pieces, out, /)\n--\n\n"
"Write J, A, V, D at times (s) into out (4 x len(times)), from a journey's _pieces(): its\n"
"boundaries, jerks, starts and pieces (one row of 12 coefficients a piece); float64,\n"
"C-contiguous. ValueError if a time is not finite. lift_kinematics.plan.journey._sample_python\n"
"is the same function in Python.");

/* plan_move's scalar core compiled: move.solve_piece, the member of move._plan_up and the
 * phases of move._family_phases, float operation by float operation in the Python's order
 * (the references: move._solve_piece_python, move._move_phases_python and
 * move._stop_phases_python; test/plan/test_move_compiled.py compares them to the bit).
 * Python's min(x, y) and max(x, y) are py_min and py_max; math.ulp is py_ulp; x ** 2 is
 * pow(x, two) as float.__pow__ calls it (two volatile: gcc would fold pow(x, 2.0) to x*x).
 * Where the Python would raise (a division by 0, the square root of a negative number, an
 * overflowing power) or would sort a NaN, and for arguments that are not all exact floats
 * (kind an exact int 0..3), the compiled function calls its Python reference instead
 * (bind_move gives them), which returns or raises what it does: the two agree for every
 * input by construction there. */
static volatile double two = 2.0;
static PyObject *move_references[3]; /* _solve_piece_python, _move_phases_python, _stop_phases_python */

typedef struct {
    double a1, h1, a2, h2;
} Member;

/* The first reason the Python would raise; the compiled result is then not used. */
typedef struct {
    int fault;
} Guard;

static inline double
q_div(double x, double y, Guard *guard)
{
    if (y == 0.0) {
        guard->fault = 1;
        return 0.0;
    }
    return x / y;
}

static inline double
q_sqrt(double x, Guard *guard)
{
    if (x < 0.0) {
        guard->fault = 1;
        return 0.0;
    }
    return sqrt(x);
}

/* math.ulp(x) */
static double
py_ulp(double x)
{
    if (isnan(x)) {
        return x;
    }
    x = fabs(x);
    if (isinf(x)) {
        return x;
    }
    double next = nextafter(x, INFINITY);
    if (isinf(next)) {
        return x - nextafter(x, -INFINITY);
    }
    return next - x;
}

/* profile.displacement(v0, a0, j, *m) and, given `rate`, its derivative along it. */
static double
move_displacement(double v0, double a0, double j, Member m, const Member *rate, double *slope,
                  Guard *guard)
{
    double a1 = m.a1, h1 = m.h1, a2 = m.a2, h2 = m.h2;
    double t_a = q_div(a1 - a0, j, guard);
    double v_a = v0 + 0.5 * t_a * (a0 + a1);
    double v_b = v_a + a1 * h1;
    double t_m = q_div(a1 + a2, j, guard);
    double t_g = q_div(a2, j, guard);
    double v_f = 0.5 * a2 * t_g;
    double v_e = v_f + a2 * h2;
    double moved = (
        0.5 * t_a * (v0 + v_a) - j * t_a * t_a * t_a / 12.0 + 0.5 * h1 * (v_a + v_b)
        + 0.5 * t_m * (v_b + v_e) + j * t_m * t_m * t_m / 12.0 + 0.5 * h2 * (v_e + v_f)
        + 0.5 * t_g * v_f - j * t_g * t_g * t_g / 12.0);
    if (rate == NULL) {
        return moved;
    }
    double shared = q_div(0.5 * (v_b + v_e), j, guard) + 0.25 * t_m * t_m;
    double d_a1 = (q_div(0.5 * (v0 + v_a + t_a * a1), j, guard) - 0.25 * t_a * t_a
                   + h1 * (q_div(a1, j, guard) + 0.5 * h1) + shared
                   + 0.5 * t_m * (q_div(a1, j, guard) + h1));
    double d_a2 = (shared + 0.5 * t_m * (q_div(a2, j, guard) + h2)
                   + h2 * (q_div(a2, j, guard) + 0.5 * h2)
                   + q_div(0.5 * (v_f + t_g * a2), j, guard) - 0.25 * t_g * t_g);
    *slope = (d_a1 * rate->a1 + (v_b + 0.5 * t_m * a1) * rate->h1 + d_a2 * rate->a2
              + (v_e + 0.5 * t_m * a2) * rate->h2);
    return moved;
}

/* profile.deceleration: peak |A| and hold from (vp, 0) to rest. */
static void
move_deceleration(double vp, double a, double j, double *peak, double *hold, Guard *guard)
{
    if (vp * j <= a * a) {
        *peak = q_sqrt(vp * j, guard);
        *hold = 0.0;
        return;
    }
    *peak = a;
    *hold = q_div(vp, a, guard) - q_div(a, j, guard);
}

/* profile.at_a1 */
static Member
move_at_a1(double a1, double a, double j, double k, Guard *guard)
{
    double a2 = q_sqrt(py_max(a1 * a1 - k, 0.0), guard);
    if (a2 <= a) {
        return (Member){a1, 0.0, a2, 0.0};
    }
    double peak = q_div(a1 * a1 - k, j, guard);
    return (Member){a1, 0.0, a, py_max(q_div(peak, a, guard) - q_div(a, j, guard), 0.0)};
}

/* profile.at_peak */
static Member
move_at_peak(double vp, double a, double j, double k, Guard *guard)
{
    double h1 = py_max(q_div(vp - q_div(a * a - k, j, guard), a, guard), 0.0);
    double a2, h2;
    move_deceleration(vp, a, j, &a2, &h2, guard);
    return (Member){a, h1, a2, h2};
}

/* profile.MEMBERS[kind](x, a, j, k): the member at x and its rate. */
static Member
move_member(int kind, double x, double a, double j, double k, Member *rate, Guard *guard)
{
    if (kind == 0) { /* member_u */
        double ratio = q_div(k, x * x, guard);
        *rate = (Member){0.5 - 0.5 * ratio, 0.0, 0.5 + 0.5 * ratio, 0.0};
        return (Member){0.5 * (x + q_div(k, x, guard)), 0.0,
                        py_max(0.5 * (x - q_div(k, x, guard)), 0.0), 0.0};
    }
    if (kind == 1) { /* member_a1 */
        Member profile = move_at_a1(x, a, j, k, guard);
        if (profile.h2 > 0.0) {
            *rate = (Member){1.0, 0.0, 0.0, q_div(2.0 * x, j * a, guard)};
        }
        else {
            *rate = (Member){1.0, 0.0, profile.a2 > 0.0 ? x / profile.a2 : 0.0, 0.0};
        }
        return profile;
    }
    if (kind == 2) { /* member_a2 */
        Member member = {a, py_max(q_div(x * x - a * a + k, j * a, guard), 0.0), x, 0.0};
        *rate = (Member){0.0, q_div(2.0 * x, j * a, guard), 1.0, 0.0};
        return member;
    }
    double r = q_div(1.0, a, guard); /* member_vp */
    Member member = move_at_peak(x, a, j, k, guard);
    *rate = (Member){0.0, r, 0.0, r};
    return member;
}

/* move._solve_increasing and solve_piece: the member of piece `kind` moving `distance`. */
static Member
move_solve_piece(int kind, double lo, double hi, double f_lo, double f_hi, double v0,
                 double a0, double distance, double a, double j, double k, Guard *guard)
{
    double quadratic = kind == 3 ? q_div(1.0, a, guard) : 0.0;
    double x;
    Member member, rate;
    if (quadratic > 0.0) {
        double width = hi - lo;
        double slope = q_div(f_hi - f_lo, width, guard) - quadratic * width;
        x = lo - q_div(2.0 * f_lo,
                       slope + q_sqrt(slope * slope - 4.0 * quadratic * f_lo, guard), guard);
    }
    else {
        x = lo - q_div(f_lo * (hi - lo), f_hi - f_lo, guard);
    }
    for (int i = 0; i < 100 && !guard->fault; i++) {
        if (!(lo < x && x < hi)) {
            x = 0.5 * (lo + hi);
        }
        double slope;
        member = move_member(kind, x, a, j, k, &rate, guard);
        double value = move_displacement(v0, a0, j, member, &rate, &slope, guard);
        value -= distance;
        if (value < 0.0) {
            lo = x;
        }
        else if (value > 0.0) {
            hi = x;
        }
        else {
            break;
        }
        double step = slope > 0.0 ? value / slope : INFINITY;
        if (fabs(step) <= 2.0 * py_ulp(x)
                || hi - lo <= 2.0 * py_ulp(py_max(fabs(lo), fabs(hi)))) {
            x = py_min(py_max(x - step, lo), hi);
            break;
        }
        x -= step;
    }
    return move_member(kind, x, a, j, k, &rate, guard);
}

/* The exact floats of args[from..from+n-1] into out, or 0 if one is not an exact float. */
static int
exact_floats(PyObject *const *args, int from, int n, double *out)
{
    for (int i = 0; i < n; i++) {
        if (!PyFloat_CheckExact(args[from + i])) {
            return 0;
        }
        out[i] = PyFloat_AS_DOUBLE(args[from + i]);
    }
    return 1;
}

static PyObject *
member_tuple(Member m)
{
    return Py_BuildValue("(dddd)", m.a1, m.h1, m.a2, m.h2);
}

/* Call reference `which` with the arguments, where the compiled path declines. */
static PyObject *
move_reference(int which, const char *name, PyObject *const *args, Py_ssize_t nargs)
{
    if (move_references[which] == NULL) {
        PyErr_Format(PyExc_RuntimeError, "%s: bind_move was not called", name);
        return NULL;
    }
    return PyObject_Vectorcall(move_references[which], args, nargs, NULL);
}

static PyObject *
solve_piece(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    double x[10];
    if (nargs != 11 || !PyLong_CheckExact(args[0]) || !exact_floats(args, 1, 10, x)) {
        return move_reference(0, "solve_piece", args, nargs);
    }
    long kind = PyLong_AsLong(args[0]);
    if (kind < 0 || kind > 3) { /* -1 with an OverflowError too */
        PyErr_Clear();
        return move_reference(0, "solve_piece", args, nargs);
    }
    Guard guard = {0};
    Member m = move_solve_piece((int)kind, x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7],
                                x[8], x[9], &guard);
    if (guard.fault) {
        return move_reference(0, "solve_piece", args, nargs);
    }
    return member_tuple(m);
}

/* profile.family_constants */
static void
move_family_constants(double v0, double a0, double j, double *vn, double *k, Guard *guard)
{
    *vn = v0 + q_div(0.5 * a0 * fabs(a0), j, guard);
    if (fabs(*vn) <= 1e-12 * (fabs(v0) + q_div(0.5 * a0 * a0, j, guard))) {
        *vn = 0.0;
    }
    *k = (a0 > 0.0 ? a0 * a0 : 0.0) - j * *vn;
}

/* profile.stop_profile */
static Member
move_stop_profile(double a0, double a, double j, double vn, double k, Guard *guard)
{
    if (vn >= 0.0) {
        double low = py_min(a0, 0.0);
        double square = low < 0.0 ? pow(-low, two) : (low == 0.0 ? 0.0 : pow(low, two));
        if (isinf(square) && isfinite(low)) {
            guard->fault = 1; /* float.__pow__'s OverflowError */
        }
        double a2, h2;
        move_deceleration(vn + q_div(square, j, guard), a, j, &a2, &h2, guard);
        return (Member){a0, 0.0, a2, h2};
    }
    if (k <= a * a) {
        return (Member){q_sqrt(k, guard), 0.0, 0.0, 0.0};
    }
    return (Member){a, py_max(q_div(k - a * a, j * a, guard), 0.0), 0.0, 0.0};
}

/* A point of move._plan_up: on_peak (kind 'vp', else 'a1'), x, member, gap. */
typedef struct {
    int on_peak;
    double x;
    Member member;
    double gap;
} Point;

static Point
move_point(int on_peak, double x, double v0, double a0, double distance, double a, double j,
           double k, Guard *guard)
{
    Point p = {on_peak, x, {0.0, 0.0, 0.0, 0.0}, 0.0};
    p.member = on_peak ? move_at_peak(x, a, j, k, guard) : move_at_a1(x, a, j, k, guard);
    p.gap = move_displacement(v0, a0, j, p.member, NULL, NULL, guard) - distance;
    return p;
}

/* sorted() of n non-NaN floats: a stable insertion sort (the same order as Python's). */
static void
sort_turns(double *x, int n)
{
    for (int i = 1; i < n; i++) {
        double pivot = x[i];
        int m = i;
        while (m > 0 && pivot < x[m - 1]) {
            x[m] = x[m - 1];
            m--;
        }
        x[m] = pivot;
    }
}

static int
has_nan(const double *x, int n)
{
    for (int i = 0; i < n; i++) {
        if (isnan(x[i])) {
            return 1;
        }
    }
    return 0;
}

/* move._plan_up: the up-frame member moving `distance` and the cruise time. */
static Member
move_plan_up(double v0, double a0, double distance, double v, double a, double j, double vn,
             double k, double *cruise, Guard *guard)
{
    *cruise = 0.0;
    double a1_cruise = q_sqrt(py_max(k + j * v, 0.0), guard);
    double a1_low = 0.0, vp_low = 0.0;
    int has_low = 1;
    if (vn >= 0.0) {
        a1_low = a0;
    }
    else if (k <= a * a) {
        a1_low = q_sqrt(k, guard);
    }
    else {
        has_low = 0;
    }
    int reaches_a = !has_low || a1_cruise > a;
    if (reaches_a) {
        vp_low = !has_low ? 0.0 : py_max(q_div(a * a - k, j, guard), 0.0);
    }
    Point high = reaches_a
        ? move_point(1, py_max(vp_low, v), v0, a0, distance, a, j, k, guard)
        : move_point(0, py_max(a1_low, a1_cruise), v0, a0, distance, a, j, k, guard);
    if (high.gap < 0.0) {
        *cruise = q_div(-high.gap, v, guard);
        return high.member;
    }
    int kinds[8], n = 0;
    double xs[8];
    if (has_low) {
        double a1_high = py_min(a, a1_cruise);
        double turns[5] = {a1_low, a1_high};
        int m = 2;
        if (a1_low < 0.0 && 0.0 < a1_high) {
            turns[m++] = 0.0;
        }
        if (a * a + k > 0.0) {
            double edge = q_sqrt(a * a + k, guard);
            if (a1_low < -edge && -edge < a1_high) {
                turns[m++] = -edge;
            }
            if (a1_low < edge && edge < a1_high) {
                turns[m++] = edge;
            }
        }
        if (has_nan(turns, m)) {
            guard->fault = 1;
        }
        sort_turns(turns, m);
        for (int i = 0; i < m; i++) {
            kinds[n] = 0;
            xs[n++] = turns[i];
        }
    }
    if (reaches_a) {
        double turns[3] = {vp_low, v};
        int m = 2;
        double corner = q_div(a * a, j, guard);
        if (vp_low < corner && corner < v) {
            turns[m++] = q_div(a * a, j, guard);
        }
        if (has_nan(turns, m)) {
            guard->fault = 1;
        }
        sort_turns(turns, m);
        for (int i = 0; i < m; i++) {
            kinds[n] = 1;
            xs[n++] = turns[i];
        }
    }
    if (guard->fault) {
        return high.member;
    }
    Point low;
    int has_low_point = 0, bottom = 0, top = n - 1;
    while (top - bottom > 1) {
        int middle_index = (bottom + top) / 2;
        Point middle = move_point(kinds[middle_index], xs[middle_index], v0, a0, distance, a,
                                  j, k, guard);
        if (middle.gap >= 0.0) {
            high = middle;
            top = middle_index;
        }
        else {
            low = middle;
            has_low_point = 1;
            bottom = middle_index;
        }
    }
    if (!has_low_point) {
        low = move_point(kinds[bottom], xs[bottom], v0, a0, distance, a, j, k, guard);
    }
    if (high.gap == 0.0 || low.gap >= 0.0 || low.on_peak != high.on_peak) {
        return low.gap < 0.0 ? high.member : low.member;
    }
    /* profile.piece */
    int kind;
    double x_low = low.x, x_high = high.x;
    double middle = 0.5 * (x_low + x_high);
    if (!low.on_peak) {
        if (k > 0.0 && x_low >= 0.0 && middle * middle - k < a * a) {
            kind = 0;
            x_low = low.member.a1 + low.member.a2;
            x_high = high.member.a1 + high.member.a2;
        }
        else {
            kind = 1;
        }
    }
    else if (middle * j < a * a) {
        kind = 2;
        x_low = low.member.a2;
        x_high = high.member.a2;
    }
    else {
        kind = 3;
    }
    return move_solve_piece(kind, x_low, x_high, low.gap, high.gap, v0, a0, distance, a, j,
                            k, guard);
}

/* One phase (length, jerk, A at start, forward, exact V if has_exact else None). */
typedef struct {
    double length, jerk, start;
    int forward, has_exact;
    double exact;
} Phase;

/* move._family_phases: the non-empty phases into `phases` (7 at most); returns how many. */
static int
move_family_phases(Member m, double cruise, double a0, double v, double j, double sign,
                   Phase *phases, Guard *guard)
{
    double a1 = m.a1, h1 = m.h1, a2 = m.a2, h2 = m.h2;
    double sj = sign * j;
    int n = 0;
    if (a1 >= 0.0) { /* A crosses 0 during the deceleration: split there for the cruise */
        phases[n++] = (Phase){q_div(a1 - a0, j, guard), sj, sign * a0, 1, 0, 0.0};
        phases[n++] = (Phase){h1, 0.0, sign * a1, 1, 0, 0.0};
        phases[n++] = (Phase){q_div(a1, j, guard), -sj, sign * a1, 1, 0, 0.0};
        phases[n++] = (Phase){cruise, 0.0, 0.0, 1, 1, sign * v};
        phases[n++] = (Phase){q_div(a2, j, guard), -sj, 0.0, 0, 0, 0.0};
    }
    else { /* easing the braking, then a stop */
        phases[n++] = (Phase){q_div(a1 - a0, j, guard), sj, sign * a0, 1, 0, 0.0};
        phases[n++] = (Phase){q_div(a1 + a2, j, guard), -sj, sign * a1, 0, 0, 0.0};
    }
    phases[n++] = (Phase){h2, 0.0, -sign * a2, 0, 0, 0.0};
    phases[n++] = (Phase){q_div(a2, j, guard), sj, -sign * a2, 0, 0, 0.0};
    int kept = 0;
    for (int i = 0; i < n; i++) {
        if (phases[i].length > 0.0) {
            phases[kept++] = phases[i];
        }
    }
    if (kept) { /* the last phase is anchored at rest at the end in any case */
        phases[kept - 1].forward = 0;
        phases[kept - 1].has_exact = 0;
    }
    return kept;
}

/* A float object of x: the shared 0.0 for +0.0 (the phases' many zeros), else a new one. */
static PyObject *
phase_float(double x)
{
    if (x == 0.0 && !signbit(x)) {
        return Py_NewRef(zero);
    }
    return PyFloat_FromDouble(x);
}

/* The phases as Motion takes them: a list of (length, jerk, A, forward, exact or None). */
static PyObject *
phase_list(const Phase *phases, int n)
{
    PyObject *list = PyList_New(n);
    if (list == NULL) {
        return NULL;
    }
    for (int i = 0; i < n; i++) {
        const Phase *p = &phases[i];
        PyObject *item = PyTuple_New(5);
        if (item == NULL) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, i, item);
        PyObject *fields[5] = {
            phase_float(p->length), phase_float(p->jerk), phase_float(p->start),
            Py_NewRef(p->forward ? Py_True : Py_False),
            p->has_exact ? phase_float(p->exact) : Py_NewRef(Py_None)};
        int failed = 0;
        for (int f = 0; f < 5; f++) {
            failed |= fields[f] == NULL;
            PyTuple_SET_ITEM(item, f, fields[f]); /* NULL items are safe to release */
        }
        if (failed) {
            Py_DECREF(list);
            return PyErr_NoMemory();
        }
    }
    return list;
}

/* move._move_phases_python's phases into `phases`; returns how many. */
static int
move_core(double p0, double v0, double a0, double target, double v, double a, double j,
          Phase *phases, Guard *guard)
{
    double distance = target - p0, vn, k;
    move_family_constants(v0, a0, j, &vn, &k, guard);
    Member stop = move_stop_profile(a0, a, j, vn, k, guard);
    double stop_distance = move_displacement(v0, a0, j, stop, NULL, NULL, guard);
    if (fabs(distance - stop_distance)
            <= 1e-12 * py_max(py_max(fabs(p0), fabs(target)), fabs(stop_distance))) {
        return move_family_phases(stop, 0.0, a0, v, j, 1.0, phases, guard);
    }
    double sign = 1.0, cruise;
    if (distance < stop_distance) { /* behind the stopping point: the down frame */
        sign = -1.0;
        v0 = -v0;
        a0 = -a0;
        distance = -distance;
        move_family_constants(v0, a0, j, &vn, &k, guard);
    }
    Member member = move_plan_up(v0, a0, distance, v, a, j, vn, k, &cruise, guard);
    return move_family_phases(member, cruise, a0, v, j, sign, phases, guard);
}

/* move._stop_phases_python's phases into `phases`; returns how many, the displacement in
 * *moved. */
static int
stop_core(double v0, double a0, double v, double a, double j, Phase *phases, double *moved,
          Guard *guard)
{
    double vn, k;
    move_family_constants(v0, a0, j, &vn, &k, guard);
    Member stop = move_stop_profile(a0, a, j, vn, k, guard);
    *moved = move_displacement(v0, a0, j, stop, NULL, NULL, guard);
    return move_family_phases(stop, 0.0, a0, v, j, 1.0, phases, guard);
}

static PyObject *
move_phases(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    double x[7];
    if (nargs != 7 || !exact_floats(args, 0, 7, x)) {
        return move_reference(1, "move_phases", args, nargs);
    }
    Guard guard = {0};
    Phase phases[7];
    int n = move_core(x[0], x[1], x[2], x[3], x[4], x[5], x[6], phases, &guard);
    if (guard.fault) {
        return move_reference(1, "move_phases", args, nargs);
    }
    return phase_list(phases, n);
}

static PyObject *
stop_phases(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    double x[5], moved;
    if (nargs != 5 || !exact_floats(args, 0, 5, x)) {
        return move_reference(2, "stop_phases", args, nargs);
    }
    Guard guard = {0};
    Phase phases[7];
    int n = stop_core(x[0], x[1], x[2], x[3], x[4], phases, &moved, &guard);
    if (guard.fault) {
        return move_reference(2, "stop_phases", args, nargs);
    }
    PyObject *list = phase_list(phases, n);
    if (list == NULL) {
        return NULL;
    }
    return Py_BuildValue("(dN)", moved, list);
}

static PyObject *
bind_move(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    if (nargs != 3) {
        PyErr_Format(PyExc_TypeError, "bind_move takes 3 arguments (%zd given)", nargs);
        return NULL;
    }
    for (int i = 0; i < 3; i++) {
        if (!PyCallable_Check(args[i])) {
            PyErr_SetString(PyExc_TypeError, "bind_move: references must be callable");
            return NULL;
        }
    }
    for (int i = 0; i < 3; i++) {
        Py_XSETREF(move_references[i], Py_NewRef(args[i]));
    }
    Py_RETURN_NONE;
}

PyDoc_STRVAR(solve_piece_doc,
"solve_piece(kind, x_low, x_high, gap_low, gap_high, v0, a0, distance, a, j, k)\n--\n\n"
"Return the up-frame family member (a1, h1, a2, h2) on one piece that moves distance m.\n"
"lift_kinematics.plan.move._solve_piece_python is the same function in Python, the\n"
"reference, and its docstring says more; it is called instead for arguments that are not\n"
"an exact int kind 0..3 and exact floats, and where it would raise.");

PyDoc_STRVAR(move_phases_doc,
"move_phases(p0, v0, a0, target, v, a, j)\n--\n\n"
"Return plan_move's phases from a moving state (a list of (length, jerk, A, forward,\n"
"exact V or None)). lift_kinematics.plan.move._move_phases_python is the same function in\n"
"Python, the reference (called instead for arguments that are not exact floats and\n"
"where it would raise).");

PyDoc_STRVAR(stop_phases_doc,
"stop_phases(v0, a0, v, a, j)\n--\n\n"
"Return plan_stop's (displacement m, phases). lift_kinematics.plan.move._stop_phases_python\n"
"is the same function in Python, the reference (called instead as for move_phases).");

PyDoc_STRVAR(bind_move_doc,
"bind_move($module, solve_piece, move_phases, stop_phases, /)\n--\n\n"
"Give solve_piece, move_phases and stop_phases the Python references they fall back on.");

/* plan_move and plan_stop themselves, compiled (bind_plan_move gives them their types and
 * references): a MotionState of finite floats (exact types), a finite float target and
 * one-jerk LiftLimits the state can be planned from make the Motion here, without a
 * Python frame: checked_state's planning_limits, move_phases and Motion.__init__'s running
 * sum of the phase lengths, in the Python's order; from rest, the compiled plan_journey's
 * Journey and move._journey_motion's phases. Anything else (wrong types, a value that
 * is not finite, a state at rest or beyond the limits, four jerks, keywords, a duration
 * beyond float64) calls the reference, move._plan_move_python or _plan_stop_python, with
 * the same arguments: its result and its errors, messages included. */
static PyObject *plan_move_types[3]; /* MotionState, Motion, LiftLimits */
static PyObject *plan_move_references[2]; /* _plan_move_python, _plan_stop_python */
static PyObject *limit_names[4];   /* max_velocity, max_acceleration, max_jerk, _template */
static PyObject *motion_slots[5];  /* _record, _phases, _boundaries, _arrays, _extent */
static PyObject *empty_tuple;

/* Read a finite exact float attribute of limits into *out; 0 if it is not one (or on an
 * error, cleared: the reference says what is wrong). */
static int
limit_of(PyObject *limits, PyObject *name, double *out)
{
    PyObject *value = PyObject_GetAttr(limits, name);
    if (value == NULL) {
        PyErr_Clear();
        return 0;
    }
    int ok = PyFloat_CheckExact(value) && isfinite(PyFloat_AS_DOUBLE(value));
    if (ok) {
        *out = PyFloat_AS_DOUBLE(value);
    }
    Py_DECREF(value);
    return ok;
}

/* The state's fields and the limits (v, a, j as given, then widened as planning_limits
 * widens them) if the compiled path takes them, else 0. */
static int
quick_state(PyObject *state, PyObject *limits, double *x, double *limit)
{
    if (plan_move_types[0] == NULL || (PyObject *)Py_TYPE(state) != plan_move_types[0]
            || (PyObject *)Py_TYPE(limits) != plan_move_types[2]
            || PyTuple_GET_SIZE(state) != 3) {
        return 0;
    }
    for (int i = 0; i < 3; i++) {
        PyObject *field = PyTuple_GET_ITEM(state, i);
        if (!PyFloat_CheckExact(field) || !isfinite(PyFloat_AS_DOUBLE(field))) {
            return 0;
        }
        x[i] = PyFloat_AS_DOUBLE(field);
    }
    PyObject *template = PyObject_GetAttr(limits, limit_names[3]);
    if (template == NULL) {
        PyErr_Clear();
        return 0;
    }
    Py_DECREF(template);
    if (template != Py_None) { /* four jerks */
        return 0;
    }
    for (int i = 0; i < 3; i++) {
        if (!limit_of(limits, limit_names[i], &limit[i])) {
            return 0;
        }
    }
    /* profile.planning_limits: refused states go to the reference, which says why. */
    double v0 = x[1], a0 = x[2], v = limit[0], a = limit[1], j = limit[2];
    if (!(v > 0.0 && a > 0.0 && j > 0.0)) { /* as LiftLimits keeps them */
        return 0;
    }
    double vn = v0 + 0.5 * a0 * fabs(a0) / j;
    double edge = 1.0 + 1e-12;
    if (fabs(v0) > v * edge || fabs(a0) > a * edge || fabs(vn) > v * edge) {
        return 0;
    }
    limit[3] = py_max(py_max(v, fabs(v0)), fabs(vn));
    limit[4] = py_max(a, fabs(a0));
    return 1;
}

/* A Motion (state, end, limits, condition, phases[, journey]) as Motion.__init__ makes it:
 * from a moving state (journey NULL, condition None) the phase end times are the running
 * sum of the lengths; from rest they are the journey's, its duration 4 T1 + 2 T2 + T4 as
 * Journey.duration sums it. NULL with no error set if the duration is not finite (the
 * reference raises). */
static PyObject *
new_motion(PyObject *state, PyObject *end, PyObject *limits, PyObject *condition,
           const Phase *phases, int n, PyObject *journey)
{
    double duration = 0.0, ends[7];
    if (journey == NULL) {
        for (int i = 0; i < n; i++) {
            duration += phases[i].length;
            ends[i] = duration;
        }
    }
    else {
        PyObject *const *fields = ((PyTupleObject *)journey)->ob_item;
        duration = 4.0 * PyFloat_AS_DOUBLE(fields[3]) + 2.0 * PyFloat_AS_DOUBLE(fields[4])
                   + PyFloat_AS_DOUBLE(fields[5]);
    }
    if (!isfinite(duration)) {
        return NULL;
    }
    PyObject *list = phase_list(phases, n);
    PyObject *boundaries = list == NULL ? NULL
                           : journey != NULL ? Py_NewRef(journey) : PyList_New(n);
    PyObject *record = NULL, *motion = NULL;
    if (boundaries == NULL) {
        goto fail;
    }
    for (int i = 0; journey == NULL && i < n; i++) {
        PyObject *item = PyFloat_FromDouble(ends[i]);
        if (item == NULL) {
            goto fail;
        }
        PyList_SET_ITEM(boundaries, i, item);
    }
    record = Py_BuildValue("(OOOOd)", state, end, limits, condition, duration);
    if (record == NULL) {
        goto fail;
    }
    PyTypeObject *type = (PyTypeObject *)plan_move_types[1];
    motion = type->tp_new(type, empty_tuple, NULL);
    if (motion == NULL) {
        goto fail;
    }
    PyObject *values[5] = {record, list, boundaries, Py_None, Py_None};
    for (int i = 0; i < 5; i++) {
        if (PyObject_GenericSetAttr(motion, motion_slots[i], values[i]) < 0) {
            goto fail;
        }
    }
    Py_DECREF(record);
    Py_DECREF(list);
    Py_DECREF(boundaries);
    return motion;
fail:
    Py_XDECREF(motion);
    Py_XDECREF(record);
    Py_XDECREF(list);
    Py_XDECREF(boundaries);
    if (!PyErr_Occurred()) {
        PyErr_NoMemory();
    }
    return NULL;
}

/* journey._plan_any's conditions B and C at one jerk (below full_speed_distance), as a
 * Journey of the float `distance` (|distance| = d), in its float operations and order; NULL
 * with no error set where it declines (limits it cannot read, a time beyond float64: the
 * full path decides). */
static PyObject *short_names[3]; /* full_speed_distance, full_acceleration_distance,
                                  * speed_up_jerk_time */
static PyObject *condition_names[2]; /* "B", "C" */

static PyObject *
short_journey(PyObject *distance, PyObject *limits, double d, double a, double j)
{
    double full_speed, full_acceleration, t_jerk;
    if (plan_types[0] == NULL || !limit_of(limits, short_names[0], &full_speed)
            || !limit_of(limits, short_names[1], &full_acceleration)
            || !limit_of(limits, short_names[2], &t_jerk) || !(d < full_speed)) {
        return NULL;
    }
    double fields[5]; /* jerk_time, constant_acceleration_time, cruise_time, peaks */
    PyObject *condition;
    if (d >= full_acceleration) { /* B */
        double t_const = (2.0 * (d / a - 2.0 * t_jerk * t_jerk)
                          / (3.0 * t_jerk + sqrt(t_jerk * t_jerk + 4.0 * d / a)));
        if (t_const < 0.0) {
            t_const = 0.0;
        }
        if (!(4.0 * t_jerk + 2.0 * t_const <= DBL_MAX)) {
            return NULL;
        }
        double values[5] = {t_jerk, t_const, 0.0, a, a * (t_jerk + t_const)};
        memcpy(fields, values, sizeof fields);
        condition = condition_names[0];
    }
    else { /* C */
        double ratio = 0.5 * d / j;
        t_jerk = ratio >= SMALLEST_NORMAL ? cbrt(ratio) : cbrt(d) / cbrt(2.0 * j);
        if (!(4.0 * t_jerk <= DBL_MAX)) {
            return NULL;
        }
        double values[5] = {t_jerk, 0.0, 0.0, j * t_jerk, j * t_jerk * t_jerk};
        memcpy(fields, values, sizeof fields);
        condition = condition_names[1];
    }
    PyTypeObject *type = (PyTypeObject *)plan_types[0];
    PyObject *journey = type->tp_alloc(type, JOURNEY_SIZE);
    if (journey == NULL) {
        PyErr_Clear(); /* the full path tries again */
        return NULL;
    }
    PyTuple_SET_ITEM(journey, 0, Py_NewRef(distance));
    PyTuple_SET_ITEM(journey, 1, Py_NewRef(limits));
    PyTuple_SET_ITEM(journey, 2, Py_NewRef(condition));
    for (int i = 0; i < 5; i++) {
        PyObject *item = phase_float(fields[i]);
        if (item == NULL) {
            PyErr_Clear();
            Py_DECREF(journey); /* its unset items are NULL: safe to release */
            return NULL;
        }
        PyTuple_SET_ITEM(journey, 3 + i, item);
    }
#if PY_VERSION_HEX >= 0x030E0000
    ((PyTupleObject *)journey)->ob_hash = -1;
#endif
    return journey;
}

/* move._journey_motion at one jerk: plan_journey's Journey of target - p0 and its phases
 * +j, 0 (but in C), -j, cruise (in A), -j, 0 (but in C), +j; NULL with no error set where
 * the reference is to say what happens (no Journey of floats, a duration beyond float64). */
static PyObject *
rest_motion(PyObject *module, PyObject *state, PyObject *target, PyObject *limits,
            double distance, double a, double j)
{
    PyObject *d = PyFloat_FromDouble(distance);
    if (d == NULL) {
        return NULL;
    }
    /* plan_journey: its quick path, else B and C here, else its full path */
    PyObject *quick_args[3] = {plan_types[0], d, limits};
    PyObject *journey = plan_types[0] == NULL ? NULL : full_speed_journey(module, quick_args, 3);
    if (journey == Py_None) {
        Py_DECREF(journey);
        journey = short_journey(d, limits, fabs(distance), a, j);
        if (journey == NULL) {
            PyObject *journey_args[2] = {d, limits};
            journey = plan_journey(module, journey_args, 2, NULL);
        }
    }
    Py_DECREF(d);
    if (journey == NULL) {
        PyErr_Clear(); /* the reference raises it again */
        return NULL;
    }
    PyObject *const *fields = ((PyTupleObject *)journey)->ob_item;
    if ((PyObject *)Py_TYPE(journey) != plan_types[0] || PyTuple_GET_SIZE(journey) != 8
            || !PyUnicode_Check(fields[2]) || !holds_floats(fields + 3, 5, -1, -1)
            || !PyFloat_CheckExact(fields[0])) {
        Py_DECREF(journey);
        return NULL;
    }
    double sign = PyFloat_AS_DOUBLE(fields[0]) < 0.0 ? -1.0 : 1.0;
    double t1 = PyFloat_AS_DOUBLE(fields[3]), t2 = PyFloat_AS_DOUBLE(fields[4]);
    double t4 = PyFloat_AS_DOUBLE(fields[5]);
    double sj = sign * j, sa = sign * PyFloat_AS_DOUBLE(fields[6]);
    int not_c = PyUnicode_CompareWithASCIIString(fields[2], "C") != 0;
    int full_speed = PyUnicode_CompareWithASCIIString(fields[2], "A") == 0;
    Phase phases[7];
    int n = 0;
    phases[n++] = (Phase){t1, sj, 0.0, 1, 0, 0.0};
    if (not_c) {
        phases[n++] = (Phase){t2, 0.0, sa, 1, 0, 0.0};
    }
    phases[n++] = (Phase){t1, -sj, sa, 1, 0, 0.0};
    if (full_speed) {
        phases[n++] = (Phase){t4, 0.0, 0.0, 1, 1, sign * PyFloat_AS_DOUBLE(fields[7])};
    }
    phases[n++] = (Phase){t1, -sj, 0.0, 0, 0, 0.0};
    if (not_c) {
        phases[n++] = (Phase){t2, 0.0, -sa, 0, 0, 0.0};
    }
    phases[n++] = (Phase){t1, sj, -sa, 0, 0, 0.0};
    PyObject *motion = new_motion(state, target, limits, fields[2], phases, n, journey);
    Py_DECREF(journey);
    return motion;
}

/* Call plan_move's (which 0) or plan_stop's (1) reference with the arguments. */
static PyObject *
plan_reference_call(int which, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames)
{
    if (plan_move_references[which] == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "plan_move: bind_plan_move was not called");
        return NULL;
    }
    return PyObject_Vectorcall(plan_move_references[which], args, nargs, kwnames);
}

static PyObject *
compiled_plan_move(PyObject *module, PyObject *const *args, Py_ssize_t nargs,
                   PyObject *kwnames)
{
    (void)module;
    double x[3], limit[5];
    if (nargs != 3 || kwnames != NULL || !PyFloat_CheckExact(args[1])
            || !quick_state(args[0], args[2], x, limit)) {
        return plan_reference_call(0, args, nargs, kwnames);
    }
    double p0 = x[0], v0 = x[1], a0 = x[2], target = PyFloat_AS_DOUBLE(args[1]);
    if (!isfinite(target) || !isfinite(target - p0)) {
        return plan_reference_call(0, args, nargs, kwnames);
    }
    PyObject *motion;
    if (v0 == 0.0 && a0 == 0.0) { /* from rest: Peters' journey */
        motion = rest_motion(module, args[0], args[1], args[2], target - p0, limit[1],
                             limit[2]);
    }
    else {
        Guard guard = {0};
        Phase phases[7];
        int n = move_core(p0, v0, a0, target, limit[3], limit[4], limit[2], phases, &guard);
        motion = guard.fault ? NULL : new_motion(args[0], args[1], args[2], Py_None, phases,
                                                 n, NULL);
    }
    if (motion == NULL && !PyErr_Occurred()) {
        return plan_reference_call(0, args, nargs, kwnames);
    }
    return motion;
}

static PyObject *
compiled_plan_stop(PyObject *module, PyObject *const *args, Py_ssize_t nargs,
                   PyObject *kwnames)
{
    (void)module;
    double x[3], limit[5];
    if (nargs != 2 || kwnames != NULL || !quick_state(args[0], args[1], x, limit)) {
        return plan_reference_call(1, args, nargs, kwnames);
    }
    Guard guard = {0};
    Phase phases[7];
    double moved;
    int n = stop_core(x[1], x[2], limit[3], limit[4], limit[2], phases, &moved, &guard);
    if (guard.fault) {
        return plan_reference_call(1, args, nargs, kwnames);
    }
    PyObject *end = PyFloat_FromDouble(x[0] + moved);
    if (end == NULL) {
        return NULL;
    }
    PyObject *motion = new_motion(args[0], end, args[1], Py_None, phases, n, NULL);
    Py_DECREF(end);
    if (motion == NULL && !PyErr_Occurred()) {
        return plan_reference_call(1, args, nargs, kwnames);
    }
    return motion;
}

static PyObject *
bind_plan_move(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    if (nargs != 5) {
        PyErr_Format(PyExc_TypeError, "bind_plan_move takes 5 arguments (%zd given)", nargs);
        return NULL;
    }
    for (int i = 0; i < 3; i++) {
        if (!PyType_Check(args[i])) {
            PyErr_SetString(PyExc_TypeError, "bind_plan_move: MotionState, Motion and "
                            "LiftLimits must be types");
            return NULL;
        }
    }
    if (!PyType_IsSubtype((PyTypeObject *)args[0], &PyTuple_Type)
            || !PyCallable_Check(args[3]) || !PyCallable_Check(args[4])) {
        PyErr_SetString(PyExc_TypeError, "bind_plan_move: MotionState must be a tuple type "
                        "and the references callable");
        return NULL;
    }
    if (empty_tuple == NULL) {
        const char *names[] = {"max_velocity", "max_acceleration", "max_jerk", "_template",
                               "_record", "_phases", "_boundaries", "_arrays", "_extent",
                               "full_speed_distance", "full_acceleration_distance",
                               "speed_up_jerk_time", "B", "C"};
        PyObject **homes[] = {
            &limit_names[0], &limit_names[1], &limit_names[2], &limit_names[3],
            &motion_slots[0], &motion_slots[1], &motion_slots[2], &motion_slots[3],
            &motion_slots[4], &short_names[0], &short_names[1], &short_names[2],
            &condition_names[0], &condition_names[1]};
        for (int i = 0; i < 14; i++) {
            *homes[i] = PyUnicode_InternFromString(names[i]);
            if (*homes[i] == NULL) {
                return NULL;
            }
        }
        empty_tuple = PyTuple_New(0);
        if (empty_tuple == NULL) {
            return NULL;
        }
    }
    for (int i = 0; i < 3; i++) {
        Py_XSETREF(plan_move_types[i], Py_NewRef(args[i]));
    }
    for (int i = 0; i < 2; i++) {
        Py_XSETREF(plan_move_references[i], Py_NewRef(args[3 + i]));
    }
    Py_RETURN_NONE;
}

PyDoc_STRVAR(plan_move_doc,
"plan_move(state, target, limits)\n--\n\n"
"Plan the time-optimal, jerk-limited motion from state (a MotionState) to rest at target m\n"
"under limits (a LiftLimits): a Motion. Compiled for a moving state of floats and one jerk,\n"
"else lift_kinematics.plan.move._plan_move_python, the reference, whose docstring says more\n"
"(its errors: ValueError for a value that is not finite or limits that cannot be kept from\n"
"the state, TypeError for wrong types).");

PyDoc_STRVAR(plan_stop_doc,
"plan_stop(state, limits)\n--\n\n"
"Plan the shortest jerk-limited stop from state: a Motion to rest. Compiled as plan_move,\n"
"else lift_kinematics.plan.move._plan_stop_python, the reference (its docstring says more).");

PyDoc_STRVAR(bind_plan_move_doc,
"bind_plan_move($module, motion_state, motion, lift_limits, plan_move, plan_stop, /)\n--\n\n"
"Give plan_move and plan_stop their types and the Python references they fall back on.");

/* four_jerk_moves.move_member's root, compiled: the member's parameter (vp, or a1 while the
 * car only eases its braking) where its displacement is `distance`, by four_jerk_moves._root
 * over four_jerk_moves' displacement of _member_vp or _member_a1, float operation by float
 * operation in the Python's order. The reference, four_jerk_moves._member_root_python, is
 * called instead for arguments it does not take (a Frame of 9 items, its SpeedChanges of 8,
 * exact floats) and where the Python would raise (test/plan/test_move_compiled.py). */
static PyObject *four_root_reference; /* four_jerk_moves._member_root_python */

enum { FR_V, FR_A, FR_B, FR_J1, FR_J2, FR_J3, FR_J4, FR_UP, FR_DOWN, FRAME_SIZE };
enum { SC_RISE, SC_FALL, SC_LIMIT, SC_K, SC_ROOT_K, SC_FLAT, SPEED_CHANGE_SIZE = 8 };

typedef struct {
    double v, a, b, j1, j2, j3, j4, up_k, down[6];
} FourFrame;

/* four_jerk_moves._ease_velocity */
static double
ease_velocity(double v0, double a0, double j4, Guard *guard)
{
    double vn = v0 - q_div(0.5 * a0 * a0, j4, guard);
    return fabs(vn) <= 1e-12 * (v0 + q_div(0.5 * a0 * a0, j4, guard)) ? 0.0 : vn;
}

/* SpeedChange.phases of the slow-down (fr.down): rise, constant, fall (s) and peak. */
static void
down_phases(const FourFrame *fr, double vp, double s, double *out, Guard *guard)
{
    const double *half = fr->down;
    double peak, constant;
    if (vp >= half[SC_FLAT]) {
        peak = half[SC_LIMIT];
        constant = q_div(vp - half[SC_FLAT], peak, guard);
    }
    else {
        peak = py_min(q_div(s, half[SC_ROOT_K], guard), half[SC_LIMIT]);
        constant = 0.0;
    }
    out[0] = q_div(peak, half[SC_RISE], guard);
    out[1] = constant;
    out[2] = q_div(peak, half[SC_FALL], guard);
    out[3] = peak;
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

/* displacement(v0, _member_vp(v0, a0, vp, fr)) - distance */
static double
gap_vp(double v0, double a0, double vp, double distance, const FourFrame *fr, Guard *guard)
{
    double forward[4][3];
    int n = 0;
    double v_start = v0, a_start = a0;
    if (a0 < 0.0) {
        forward[n][0] = q_div(-a0, fr->j4, guard);
        forward[n][1] = fr->j4;
        forward[n][2] = a0;
        n++;
        v_start = ease_velocity(v0, a0, fr->j4, guard);
        a_start = 0.0;
    }
    /* _reach(v_start, a_start, vp, fr) */
    double gain = vp - v_start;
    double a1 = q_sqrt(py_max(q_div(gain + q_div(0.5 * a_start * a_start, fr->j1, guard),
                                    fr->up_k, guard), 0.0), guard);
    double hold = 0.0;
    if (a1 >= fr->a) {
        a1 = fr->a;
        hold = py_max(q_div(gain - q_div(0.5 * (a1 * a1 - a_start * a_start), fr->j1, guard)
                            - q_div(0.5 * a1 * a1, fr->j2, guard), a1, guard), 0.0);
    }
    a1 = py_max(a1, a_start);
    double reach[3][3] = {{q_div(a1 - a_start, fr->j1, guard), fr->j1, a_start},
                          {hold, 0.0, a1},
                          {q_div(a1, fr->j2, guard), -fr->j2, a1}};
    memcpy(forward[n], reach, sizeof reach);
    n += 3;
    /* _slow_down(vp, fr) */
    double t[4];
    down_phases(fr, vp, q_sqrt(vp, guard), t, guard);
    double backward[3][3] = {{t[2], -fr->j3, 0.0}, {t[1], 0.0, -t[3]}, {t[0], fr->j4, -t[3]}};
    return four_forward(v0, (const double (*)[3])forward, n)
           + four_backward((const double (*)[3])backward, 3) - distance;
}

/* displacement(v0, _member_a1(v0, a0, a1, fr)) - distance */
static double
gap_a1(double v0, double a0, double a1, double distance, const FourFrame *fr, Guard *guard)
{
    double ease[1][3] = {{q_div(a1 - a0, fr->j4, guard), fr->j4, a0}};
    double v1 = a1 == 0.0 ? ease_velocity(v0, a0, fr->j4, guard)
                : py_max(v0 + q_div(0.5 * (a1 - a0), fr->j4, guard) * (a0 + a1), 0.0);
    /* _brake(v1, a1, fr) */
    double vq = py_max(v1 + q_div(0.5 * a1 * a1, fr->j3, guard), 0.0);
    double t[4];
    down_phases(fr, vq, q_sqrt(vq, guard), t, guard);
    double peak = py_max(t[3], -a1);
    double brake[3][3] = {{q_div(peak + a1, fr->j3, guard), -fr->j3, a1}, {t[1], 0.0, -peak},
                          {q_div(peak, fr->j4, guard), fr->j4, -peak}};
    return four_forward(v0, (const double (*)[3])ease, 1)
           + four_backward((const double (*)[3])brake, 3) - distance;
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
        double value = on_vp ? gap_vp(v0, a0, x, distance, fr, guard)
                             : gap_a1(v0, a0, x, distance, fr, guard);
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

/* The Frame's floats, or 0 if it is not a tuple of 9 with SpeedChanges of exact floats. */
static int
four_frame(PyObject *frame, FourFrame *fr)
{
    if (!PyTuple_Check(frame) || PyTuple_GET_SIZE(frame) != FRAME_SIZE) {
        return 0;
    }
    PyObject *const *items = ((PyTupleObject *)frame)->ob_item;
    PyObject *up = items[FR_UP], *down = items[FR_DOWN];
    if (!holds_floats(items, FR_UP, -1, -1) || !PyTuple_Check(up) || !PyTuple_Check(down)
            || PyTuple_GET_SIZE(up) != SPEED_CHANGE_SIZE
            || PyTuple_GET_SIZE(down) != SPEED_CHANGE_SIZE
            || !holds_floats(((PyTupleObject *)up)->ob_item, SC_FLAT + 1, -1, -1)
            || !holds_floats(((PyTupleObject *)down)->ob_item, SC_FLAT + 1, -1, -1)) {
        return 0;
    }
    double *fields[7] = {&fr->v, &fr->a, &fr->b, &fr->j1, &fr->j2, &fr->j3, &fr->j4};
    for (int i = 0; i < 7; i++) {
        *fields[i] = PyFloat_AS_DOUBLE(items[i]);
    }
    fr->up_k = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(up, SC_K));
    for (int i = 0; i <= SC_FLAT; i++) {
        fr->down[i] = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(down, i));
    }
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

static PyMethodDef quick_plan_methods[] = {
    {"full_speed_journey", (PyCFunction)(void (*)(void))full_speed_journey, METH_FASTCALL,
     full_speed_journey_doc},
    {"four_jerk_journey", (PyCFunction)(void (*)(void))four_jerk_journey, METH_FASTCALL,
     four_jerk_journey_doc},
    {"rest_journey", (PyCFunction)(void (*)(void))rest_journey, METH_FASTCALL,
     rest_journey_doc},
    {"plan_journey", (PyCFunction)(void (*)(void))plan_journey, METH_FASTCALL | METH_KEYWORDS,
     plan_journey_doc},
    {"bind_plan_journey", (PyCFunction)(void (*)(void))bind_plan_journey, METH_FASTCALL,
     bind_plan_journey_doc},
    {"sample", (PyCFunction)(void (*)(void))sample, METH_FASTCALL, sample_doc},
    {"solve_piece", (PyCFunction)(void (*)(void))solve_piece, METH_FASTCALL, solve_piece_doc},
    {"move_phases", (PyCFunction)(void (*)(void))move_phases, METH_FASTCALL, move_phases_doc},
    {"stop_phases", (PyCFunction)(void (*)(void))stop_phases, METH_FASTCALL, stop_phases_doc},
    {"bind_move", (PyCFunction)(void (*)(void))bind_move, METH_FASTCALL, bind_move_doc},
    {"plan_move", (PyCFunction)(void (*)(void))compiled_plan_move,
     METH_FASTCALL | METH_KEYWORDS, plan_move_doc},
    {"plan_stop", (PyCFunction)(void (*)(void))compiled_plan_stop,
     METH_FASTCALL | METH_KEYWORDS, plan_stop_doc},
    {"bind_plan_move", (PyCFunction)(void (*)(void))bind_plan_move, METH_FASTCALL,
     bind_plan_move_doc},
    {"four_jerk_root", (PyCFunction)(void (*)(void))four_jerk_root, METH_FASTCALL,
     four_jerk_root_doc},
    {"bind_four_jerk_root", (PyCFunction)(void (*)(void))bind_four_jerk_root, METH_FASTCALL,
     bind_four_jerk_root_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef quick_plan_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "lift_kinematics.plan._quick_plan",
    .m_doc = "plan_journey's quick path and Journey.sample, compiled.",
    .m_size = -1,
    .m_methods = quick_plan_methods,
};

PyMODINIT_FUNC
PyInit__quick_plan(void)
{
    quick_name = PyUnicode_InternFromString("_quick_full_speed");
    if (quick_name == NULL) {
        return NULL;
    }
    four_name = PyUnicode_InternFromString("_quick_four_jerks");
    if (four_name == NULL) {
        Py_CLEAR(quick_name);
        return NULL;
    }
    zero = PyFloat_FromDouble(0.0);
    PyObject *module = zero == NULL ? NULL : PyModule_Create(&quick_plan_module);
    if (module == NULL) {
        Py_CLEAR(quick_name);
        Py_CLEAR(four_name);
        Py_CLEAR(zero);
    }
    return module;
}
