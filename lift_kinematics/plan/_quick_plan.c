/* plan_journey's quick path, compiled: a condition-A journey from a float distance.
 *
 * lift_kinematics.plan.journey._full_speed_journey_python is the same function in Python and
 * the reference: both do the same float operations in the same order, so they return
 * equal Journeys to the bit (test/plan/test_quick_plan.py checks it). The same for four
 * jerks: four_jerk_full_speed_journey and journey._four_jerk_full_speed_journey_python, a
 * FourJerkJourney from LiftLimits._quick_four_jerks. This one exists for speed
 * only (issue 8: a plan as quick as one ruckig calculate): it builds the Journey without
 * tuple.__new__'s argument tuples, which cost over half of a Python plan.
 *
 * Built with -ffp-contract=off (setup.py): no fused multiply-add may change a rounding.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* LiftLimits._quick_full_speed: its length and the position of each item (kinematics.py). */
enum {
    FULL_SPEED, LONGEST, SPEED_CHANGE, VELOCITY, CONDITION, JERK_TIME, CONSTANT_TIME,
    PEAK_ACCELERATION, QUICK_SIZE
};
/* Journey's fields, in order: distance, limits, condition, jerk_time,
 * constant_acceleration_time, cruise_time, peak_acceleration, peak_velocity. */
#define JOURNEY_SIZE 8

/* LiftLimits._quick_four_jerks: its length and the position of each item (journey.py). */
enum {
    FOUR_FULL_SPEED, FOUR_LONGEST, FOUR_SPEED_CHANGE, FOUR_VELOCITY, FOUR_CONDITION, FOUR_T1,
    FOUR_T2, FOUR_T3, FOUR_T5, FOUR_T6, FOUR_T7, FOUR_PEAK_ACCELERATION,
    FOUR_PEAK_DECELERATION, FOUR_CASE, FOUR_QUICK_SIZE
};
/* FourJerkJourney's fields, in order: distance, limits, condition, phase_times,
 * peak_acceleration, peak_deceleration, peak_velocity, case; phase_times has 7. */
#define FOUR_JOURNEY_SIZE 8
#define PHASES 7

static PyObject *quick_name; /* "_quick_full_speed", interned */
static PyObject *four_name;  /* "_quick_four_jerks", interned */
static PyObject *safe_type;  /* the last journey_type that tuple.__new__ accepted */
static PyObject *safe_four_type; /* the same for four_jerk_full_speed_journey */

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

static PyObject *
full_speed_journey(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    if (nargs != 3) {
        PyErr_Format(PyExc_TypeError,
                     "full_speed_journey takes 3 arguments (%zd given)", nargs);
        return NULL;
    }
    PyObject *journey_type = args[0], *distance = args[1], *limits = args[2];
    if (check_journey_type(journey_type, &safe_type) < 0) {
        return NULL;
    }
    if (!PyFloat_CheckExact(distance)) {
        Py_RETURN_NONE;
    }
    PyObject *quick = PyObject_GetAttr(limits, quick_name);
    if (quick == NULL) {
        if (!PyErr_ExceptionMatches(PyExc_AttributeError)) {
            return NULL;
        }
        PyErr_Clear(); /* not a LiftLimits: the full path says so */
        Py_RETURN_NONE;
    }
    PyObject *journey;
    if (PyTuple_CheckExact(quick) && PyTuple_GET_SIZE(quick) == QUICK_SIZE
            && holds_floats(((PyTupleObject *)quick)->ob_item, QUICK_SIZE, CONDITION, -1)) {
        journey = quick_journey((PyTypeObject *)journey_type, distance, limits,
                                ((PyTupleObject *)quick)->ob_item);
    }
    else {
        journey = Py_NewRef(Py_None);
    }
    Py_DECREF(quick);
    return journey;
}

/* The four-jerk journey of `distance` at `quick`'s limits if it takes the quick path. */
static PyObject *
quick_four_jerk_journey(PyTypeObject *journey_type, PyObject *distance, PyObject *limits,
                        PyObject *const *quick)
{
    double full_speed = PyFloat_AS_DOUBLE(quick[FOUR_FULL_SPEED]);
    double longest = PyFloat_AS_DOUBLE(quick[FOUR_LONGEST]);
    double d = PyFloat_AS_DOUBLE(distance);
    if (!(full_speed <= d && d <= longest)) { /* not upward on the quick path: downward? */
        d = 0.0 - d;
        if (!(full_speed <= d && d <= longest)) {
            Py_RETURN_NONE;
        }
    }
    PyObject *phases = PyTuple_New(PHASES);
    if (phases == NULL) {
        return NULL;
    }
    PyObject *cruise = PyFloat_FromDouble(
        (d - PyFloat_AS_DOUBLE(quick[FOUR_SPEED_CHANGE]))
        / PyFloat_AS_DOUBLE(quick[FOUR_VELOCITY]));
    if (cruise == NULL) {
        Py_DECREF(phases);
        return NULL;
    }
    PyObject *lengths[PHASES] = {quick[FOUR_T1], quick[FOUR_T2], quick[FOUR_T3], cruise,
                                 quick[FOUR_T5], quick[FOUR_T6], quick[FOUR_T7]};
    for (int i = 0; i < PHASES; i++) {
        if (lengths[i] != cruise) { /* the new float's one reference goes to the tuple */
            Py_INCREF(lengths[i]);
        }
        PyTuple_SET_ITEM(phases, i, lengths[i]);
    }
    PyObject *journey = journey_type->tp_alloc(journey_type, FOUR_JOURNEY_SIZE);
    if (journey == NULL) {
        Py_DECREF(phases);
        return NULL;
    }
    PyObject *fields[FOUR_JOURNEY_SIZE] = {
        distance, limits, quick[FOUR_CONDITION], phases, quick[FOUR_PEAK_ACCELERATION],
        quick[FOUR_PEAK_DECELERATION], quick[FOUR_VELOCITY], quick[FOUR_CASE]};
    for (int i = 0; i < FOUR_JOURNEY_SIZE; i++) {
        if (fields[i] != phases) { /* the new tuple's one reference goes to the journey */
            Py_INCREF(fields[i]);
        }
        PyTuple_SET_ITEM(journey, i, fields[i]);
    }
#if PY_VERSION_HEX >= 0x030E0000
    ((PyTupleObject *)journey)->ob_hash = -1; /* 3.14's hash cache: not computed yet */
#endif
    return journey;
}

static PyObject *
four_jerk_full_speed_journey(PyObject *module, PyObject *const *args, Py_ssize_t nargs)
{
    (void)module;
    if (nargs != 3) {
        PyErr_Format(PyExc_TypeError,
                     "four_jerk_full_speed_journey takes 3 arguments (%zd given)", nargs);
        return NULL;
    }
    PyObject *journey_type = args[0], *distance = args[1], *limits = args[2];
    if (check_journey_type(journey_type, &safe_four_type) < 0) {
        return NULL;
    }
    if (!PyFloat_CheckExact(distance)) {
        Py_RETURN_NONE;
    }
    PyObject *quick = PyObject_GetAttr(limits, four_name);
    if (quick == NULL) {
        if (!PyErr_ExceptionMatches(PyExc_AttributeError)) {
            return NULL;
        }
        PyErr_Clear(); /* not a LiftLimits: the full path says so */
        Py_RETURN_NONE;
    }
    PyObject *journey;
    if (PyTuple_CheckExact(quick) && PyTuple_GET_SIZE(quick) == FOUR_QUICK_SIZE
            && holds_floats(((PyTupleObject *)quick)->ob_item, FOUR_QUICK_SIZE,
                            FOUR_CONDITION, FOUR_CASE)) {
        journey = quick_four_jerk_journey((PyTypeObject *)journey_type, distance, limits,
                                          ((PyTupleObject *)quick)->ob_item);
    }
    else {
        journey = Py_NewRef(Py_None);
    }
    Py_DECREF(quick);
    return journey;
}

PyDoc_STRVAR(four_jerk_full_speed_journey_doc,
"four_jerk_full_speed_journey($module, journey_type, distance, limits, /)\n--\n\n"
"Return the full-speed four-jerk journey_type of distance m at limits, or None.\n\n"
"None: distance is not a float, limits has no _quick_four_jerks, or |distance| is outside\n"
"the quick path's range. lift_kinematics.plan.journey._four_jerk_full_speed_journey_python\n"
"is the same function in Python.");

PyDoc_STRVAR(full_speed_journey_doc,
"full_speed_journey($module, journey_type, distance, limits, /)\n--\n\n"
"Return the condition-A journey_type of distance m at limits, or None if it is not one.\n\n"
"None: distance is not a float, limits has no _quick_full_speed, or |distance| is outside\n"
"the quick path's range. lift_kinematics.plan.journey._full_speed_journey_python is the same\n"
"function in Python.");

static PyMethodDef quick_plan_methods[] = {
    {"full_speed_journey", (PyCFunction)(void (*)(void))full_speed_journey, METH_FASTCALL,
     full_speed_journey_doc},
    {"four_jerk_full_speed_journey", (PyCFunction)(void (*)(void))four_jerk_full_speed_journey,
     METH_FASTCALL, four_jerk_full_speed_journey_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef quick_plan_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "lift_kinematics.plan._quick_plan",
    .m_doc = "plan_journey's quick path (condition A), compiled.",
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
    PyObject *module = PyModule_Create(&quick_plan_module);
    if (module == NULL) {
        Py_CLEAR(quick_name);
        Py_CLEAR(four_name);
    }
    return module;
}
