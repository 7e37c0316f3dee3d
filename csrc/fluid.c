/* Fluid properties: the effective bulk modulus and its table, tables of points. (The orifice
 * law and the smooth ramp are inline in internal.h: the inner loop of every evaluation.) */
#include <math.h>
#include <stdlib.h>

#include "internal.h"

/* Cavitation model of the alpha = 0 fluid: below the vapour pressure the bulk
 * modulus falls as beta u^EXH_CAV_POW, u = (p + patm)/(pvap + patm) going from 1
 * at pvap to 0 at absolute vacuum: a node that keeps being emptied holds just
 * below pvap while its vapour volume grows, and its pressure can never reach
 * vacuum (E -> 0 there, as in the entrained-air formula). */
#define EXH_CAV_POW 8

/* the entrained-air formula at absolute pressure P >= EXH_PABS_MIN, and dE/dP */
static double air_modulus(const exh_fluid* f, double P, double* dE) {
  /* E = El [1 + a (pa/P)^(1/n)] / [1 + a pa^(1/n) El / (n P^((n+1)/n))]
   * (MathWorks "Hydraulic Fluid"). */
  double n = f->npoly, a = f->alpha, el = f->beta;
  double P1n = exp(log(P) * f->inv_n);               /* P^(1/n) */
  double r = f->patm_1n / P1n;                       /* (pa/P)^(1/n) */
  double dr = -r / (n * P);                          /* d r / dP */
  double num = 1.0 + a * r;
  double g = a * f->patm_1n * el / n;                /* constant of the denominator */
  double Pq = P * P1n;                               /* P^((n+1)/n) */
  double den = 1.0 + g / Pq;
  double dden = -g * (n + 1.0) / n / (Pq * P);       /* d den / dP */
  *dE = el * (a * dr * den - num * dden) / (den * den);
  return el * num / den;
}

double* exh_fluid_table(const exh_fluid* f) {
  double* t = (double*)malloc(sizeof(double) * 6 * EXH_ETAB_N);
  if (!t) return NULL;
  for (int e = 0; e < EXH_ETAB_OCT; e++)
    for (int k = 0; k < (1 << EXH_ETAB_BITS); k++) {
      double base = ldexp(1.0, e);
      double x0 = base * (1.0 + (double)k / (1 << EXH_ETAB_BITS));
      double x1 = base * (1.0 + (double)(k + 1) / (1 << EXH_ETAB_BITS));
      double d0, d1;
      double e0 = air_modulus(f, x0, &d0), e1 = air_modulus(f, x1, &d1);
      double* s = t + 6 * ((e << EXH_ETAB_BITS) + k);
      double w = x1 - x0;
      s[0] = x0;
      s[1] = 1.0 / w;
      s[2] = e0;
      s[3] = e1;
      s[4] = d0 * w;
      s[5] = d1 * w;
    }
  return t;
}

double exh_fluid_beta(const exh_fluid* f, double p, double* dbeta) {
  if (f->alpha <= 0.0) {
    if (p >= f->pvap) {
      *dbeta = 0.0;
      return f->beta;
    }
    double span = f->pvap + f->patm;
    double u = (p + f->patm) / span;
    if (u <= 0.0) {
      *dbeta = 0.0;
      return 0.0;
    }
    double u2 = u * u, u4 = u2 * u2, u7 = u4 * u2 * u;
    *dbeta = f->beta * EXH_CAV_POW * u7 / span;
    return f->beta * u7 * u;
  }
  double P = f->patm + p;
  if (P < EXH_PABS_MIN) { /* clamp (a Newton iterate below vacuum): constant, no slope */
    double d;
    *dbeta = 0.0;
    return air_modulus(f, EXH_PABS_MIN, &d);
  }
  if (f->etab && P < 0x1p32) {
    /* Cubic Hermite segment picked from the bits of P: its binary exponent (1 Pa ..
     * 2^32 Pa) and the top EXH_ETAB_BITS bits of its mantissa, so each segment spans
     * 1/16 of an octave and the interpolation error (relative, ~w^4/384) is below
     * 1e-7. No log, exp or pow on this path. */
    return exh_etab_lookup(f->etab, P, dbeta);
  }
  return air_modulus(f, P, dbeta);
}

double exh_table_eval(const exh_table* t, double x, double* dydx) {
  int n = t->n;
  if (x <= t->x[0]) {
    *dydx = 0.0;
    return t->y[0];
  }
  if (x >= t->x[n - 1]) {
    *dydx = 0.0;
    return t->y[n - 1];
  }
  int lo = 0, hi = n - 1; /* bisection: tables are short, this is branch-light */
  while (hi - lo > 1) {
    int mid = (lo + hi) >> 1;
    if (t->x[mid] <= x) lo = mid;
    else hi = mid;
  }
  double s = (t->y[hi] - t->y[lo]) / (t->x[hi] - t->x[lo]);
  *dydx = s;
  return t->y[lo] + s * (x - t->x[lo]);
}
