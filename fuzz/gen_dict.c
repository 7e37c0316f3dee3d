/* Prints a libFuzzer dictionary for netlists from the element library itself (type names,
 * "param=" keys, signal and input names, unit spellings) plus the syntax tokens, so it never
 * drifts from csrc/elements/ and csrc/units.c. Built and run by fuzz/run.sh. */
#include <stdio.h>

#include "exh.h"

static void tok(const char* a, const char* b) { printf("\"%s%s\"\n", a, b); }

int main(void) {
  static const char* syntax[] = {"excahyd 1\\x0a", "\\x0a", ";", "#", "=", "[", "]", ":", ",",
                                 "e-6", "e6", "1e-300", "nan", "inf", "0x1p3", "tank T\\x0a",
                                 "node P V=1e-3\\x0a", " in=P", " out=T", "\\x00"};
  for (size_t i = 0; i < sizeof syntax / sizeof syntax[0]; i++) tok(syntax[i], "");
  for (int k = 0; k < exh_nunit(); k++) { /* the unit spellings */
    const char *sp, *si, *q, *ex;
    int p10, shown;
    double mul, div;
    if (exh_unit_info(k, &sp, &si, &q, &p10, &mul, &div, &ex, &shown) == 0) tok(sp, "");
  }
  for (int t = 0; t < exh_ntype(); t++) {
    tok(exh_type_name(t), " ");
    for (int k = 0; k < exh_type_nparam(t); k++) {
      const char *name, *unit, *doc;
      int kind, req;
      double def, lo, hi;
      if (exh_param_info(t, k, &name, &unit, &doc, &kind, &req, &def, &lo, &hi) == 0)
        tok(name, "=");
    }
    for (int k = 0; k < exh_type_nsignal(t); k++) {
      const char *name, *unit, *doc;
      if (exh_type_signal(t, k, &name, &unit, &doc) == 0) tok(".", name);
    }
  }
  return 0;
}
