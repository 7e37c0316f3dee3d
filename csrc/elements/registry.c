/* The registry of element types: each type is listed once, here, in documentation order
 * (the netlist reference follows it). A new type is declared in its family file and gets
 * one line below. A build may append types with EXH_EXTRA_TYPES (a list of X(name) entries
 * for the descriptors exh_type_<name> of extra family files, e.g. a test's). */
#include "family.h"

#define EXH_TYPES(X)                                                                         \
  X(header) X(fluid) X(solver) X(tank) X(node) X(orifice) X(varorifice) X(section)           \
  X(valve43) X(check) X(relief) X(overload) X(holding) X(reducing) X(counterbalance)         \
  X(regen) X(joystick) X(pump) X(varpump) X(engine) X(flowsource) X(accumulator) X(line)     \
  X(cylinder) X(motor)
#ifndef EXH_EXTRA_TYPES
#define EXH_EXTRA_TYPES(X)
#endif

#define EXH_DECLARE(n) extern const exh_type exh_type_##n;
#define EXH_ENTRY(n) &exh_type_##n,
EXH_TYPES(EXH_DECLARE)
EXH_EXTRA_TYPES(EXH_DECLARE)

const exh_type* const exh_types[] = {EXH_TYPES(EXH_ENTRY) EXH_EXTRA_TYPES(EXH_ENTRY)};
const int exh_ntypes = COUNT(exh_types);

/* the nouns of element-reference messages: "'X' is not a valve section of this circuit" */
const char* exh_role_noun(int roles) {
  if (roles & EXH_ROLE_SPOOL) return "valve section";
  if (roles & EXH_ROLE_ACTUATOR) return "cylinder or motor";
  if (roles & EXH_ROLE_ENGINE) return "diesel engine";
  return "element of the required kind";
}
