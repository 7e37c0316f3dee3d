/* excahyd circuit engine: public C interface (versioned, small).
 *
 * A circuit is built once from a netlist text into an immutable exh_model.
 * Everything that evolves (inputs, node pressures, spool positions, pump
 * displacements, poppets, energy accumulators, solver counters) lives in one
 * flat array of doubles, the state, of length exh_nstate(). A work buffer
 * (exh_work) holds scratch memory for stepping: one per thread, never shared.
 * No allocation happens while stepping, and no global state exists, so the
 * same inputs give bit-identical results in any thread.
 *
 * Units are SI throughout: Pa (gauge), m, m^2, m^3, m^3/s, s, rad/s, N, N*m, J.
 */
#ifndef EXCAHYD_EXH_H_
#define EXCAHYD_EXH_H_

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define EXH_API __declspec(dllexport)
#else
#define EXH_API __attribute__((visibility("default")))
#endif

#define EXH_API_VERSION 1       /* bumped on any incompatible change of this header */
#define EXH_NETLIST_VERSION 1   /* the netlist format version this engine reads */

typedef struct exh_model_ exh_model;  /* compiled circuit, immutable after exh_model_new */
typedef struct exh_work_ exh_work;    /* scratch memory for stepping, one per thread */

/* ---- library ----------------------------------------------------------- */
EXH_API int exh_api_version(void);
EXH_API const char* exh_version_string(void);
/* MuJoCo version this library was built against and the one it runs with
 * (mjVERSION_HEADER and mj_version()); they must be equal. */
EXH_API int exh_mujoco_version_built(void);
EXH_API int exh_mujoco_version_loaded(void);

/* 1 when the MuJoCo plugin "excahyd.hydraulics" is registered (it registers itself
 * when this library is loaded and the running MuJoCo is the one it was built for). */
EXH_API int exh_plugin_registered(void);
/* Wall time (s) spent in the plugin's compute and advance callbacks of one mjData (passed as
 * a pointer) and the number of steps, when EXCAHYD_PROFILE was set as the data was made;
 * -1 otherwise. For benchmarks. */
EXH_API int exh_plugin_timing(const void* mjdata, int instance, double* compute_s,
                              double* advance_s, long* steps);

/* ---- model ------------------------------------------------------------- */
/* Parse and compile a netlist. `source` names the text in messages (a file
 * name, or NULL). On failure returns NULL and writes one message into err
 * (errlen bytes, always NUL-terminated) naming statement, element and
 * parameter. */
EXH_API exh_model* exh_model_new(const char* text, const char* source, char* err, int errlen);
EXH_API void exh_model_free(exh_model* m);

/* Override one parameter, "element.parameter" = value text (a number or a
 * table "[x:y, ...]"), on a source netlist, re-validating the element. The
 * result is a new model; the old one is untouched. NULL and err on failure. */
EXH_API exh_model* exh_model_override(const exh_model* m, const char* key, const char* value,
                                      char* err, int errlen);
/* Override several parameters together (checked once, so related values such as a relief's
 * pcrack and pfull can move in any order); a fluid or solver key adds the statement when the
 * netlist has none. Later keys win over earlier ones for the same parameter. */
EXH_API exh_model* exh_model_override_many(const exh_model* m, const char* const* keys,
                                           const char* const* values, int n, char* err,
                                           int errlen);

EXH_API int exh_nstate(const exh_model* m);    /* length of the state array */
EXH_API int exh_ninput(const exh_model* m);    /* inputs the host sets (commands, motions, speeds) */
EXH_API int exh_nsignal(const exh_model* m);   /* named outputs */
EXH_API int exh_nelement(const exh_model* m);
EXH_API int exh_nnode(const exh_model* m);

EXH_API const char* exh_input_name(const exh_model* m, int i);   /* e.g. "P1.cmd", "boom.x" */
EXH_API const char* exh_input_unit(const exh_model* m, int i);
EXH_API const char* exh_signal_name(const exh_model* m, int i);  /* e.g. "boom.pA" */
EXH_API const char* exh_signal_unit(const exh_model* m, int i);
EXH_API const char* exh_element_name(const exh_model* m, int i);
EXH_API const char* exh_element_type(const exh_model* m, int i);
EXH_API const char* exh_node_name(const exh_model* m, int i);
/* index by name, -1 if absent */
EXH_API int exh_input_index(const exh_model* m, const char* name);
EXH_API int exh_signal_index(const exh_model* m, const char* name);
EXH_API int exh_element_index(const exh_model* m, const char* name);
/* node index connected to a port or sensed-node parameter of an element, -1 if none */
EXH_API int exh_element_node(const exh_model* m, int element, const char* port);
/* element parameter value (numbers only), NaN if absent */
EXH_API double exh_element_param(const exh_model* m, int element, const char* param);

/* Effective bulk modulus of the circuit's fluid at gauge pressure p (Pa), as the
 * engine uses it; its derivative by p in *dEdp (may be NULL). */
EXH_API double exh_bulk_modulus(const exh_model* m, double p, double* dEdp);

/* The netlist text the model was built from, normalised (one statement a line). */
EXH_API const char* exh_model_netlist(const exh_model* m);

/* ---- state ------------------------------------------------------------- */
/* Write the initial state (netlist pressures, inputs at defaults, zero
 * accumulators): what a reset restores. */
EXH_API void exh_state_init(const exh_model* m, double* state);
/* Set input i. Commands are clamped to [-1, 1]; a NaN command becomes 0.
 * Returns 0 when stored as given, 1 when clamped or replaced, -1 when
 * refused (non-finite motion or speed, index out of range): then the state
 * is unchanged. */
EXH_API int exh_set_input(const exh_model* m, double* state, int i, double value);
EXH_API double exh_get_input(const exh_model* m, const double* state, int i);
/* Set the pressure of node i (not a tank) in the state, Pa. -1 if refused. The next step
 * then starts Newton from the state itself, not from the last step's trend. */
EXH_API int exh_set_pressure(const exh_model* m, double* state, int node, double p);
/* Where the parts of the state array lie: part 0 inputs, 1 dynamic states (node
 * pressures, spool travels, pump displacements, poppets), 2 energy accumulators,
 * 3 discrete states (brake timers), 4 solver counters, 5 the kept iteration matrix,
 * 6 the last step's change (the stage-1 predictor's history).
 * Returns the part's length and its offset in *offset; -1 for an unknown part. */
EXH_API int exh_state_part(const exh_model* m, int part, int* offset);

/* ---- stepping ---------------------------------------------------------- */
EXH_API exh_work* exh_work_new(const exh_model* m);
EXH_API void exh_work_free(exh_work* w);
/* Advance the state by h seconds with inputs held (cylinder extensions move
 * at their set velocities). Returns 0 on success, 1 when the step needed
 * substep splitting, -1 on failure (state left at the last good substep,
 * never NaN; the failure counter in the state is incremented). */
EXH_API int exh_step(const exh_model* m, exh_work* w, double* state, double h);
/* Evaluate every signal for the state (start of its step), out[nsignal]. */
EXH_API void exh_signals(const exh_model* m, exh_work* w, const double* state, double* out);
/* Cylinder/motor mechanical output for the host: force (N) of a cylinder, or
 * torque at the joint (N*m) of a motor, for actuator element `element`. */
EXH_API double exh_actuator_output(const exh_model* m, exh_work* w, const double* state,
                                   int element);

/* ---- documentation of the element library -------------------------------- */
EXH_API int exh_ntype(void);
EXH_API const char* exh_type_name(int t);
EXH_API const char* exh_type_doc(int t);
EXH_API int exh_type_nparam(int t);
/* kind: 0 number, 1 table, 2 node (flow port), 3 node (pressure sensed), 4 element name */
EXH_API int exh_param_info(int t, int k, const char** name, const char** unit,
                           const char** doc, int* kind, int* required, double* def,
                           double* lo, double* hi);
EXH_API int exh_type_nsignal(int t);
EXH_API int exh_type_signal(int t, int k, const char** name, const char** unit, const char** doc);

#ifdef __cplusplus
}
#endif
#endif  /* EXCAHYD_EXH_H_ */
