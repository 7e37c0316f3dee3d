/* Fluid properties: the effective bulk modulus, the volume potential and its inverse (the
 * node state, docs/numerics.md), tables of points. (The orifice law and the smooth ramp are
 * inline in internal.h: the inner loop of every evaluation.) */
#include <math.h>
#include <stdlib.h>

#include "internal.h"

/* Cavitation model of the alpha = 0 fluid: below the vapour pressure the bulk
 * modulus falls as beta u^EXH_CAV_POW, u = (p + patm)/(pvap + patm) going from 1
 * at pvap to 0 at absolute vacuum: a node that keeps being emptied holds just
 * below pvap while its vapour volume grows, and its pressure can never reach
 * vacuum (E -> 0 there, as in the entrained-air formula). exh_fluid_press in internal.h
 * holds the inverse of its potential; the power 8 is written out there. */
#define EXH_CAV_POW 8

/* the entrained-air formula at absolute pressure P >= 1 Pa, and dE/dP */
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

/* absolute pressure of a segment's end: 2^e (1 + k/16) */
static double seg_x(int s) {
  return ldexp(1.0 + (double)(s & ((1 << EXH_PTAB_BITS) - 1)) / (1 << EXH_PTAB_BITS),
               s >> EXH_PTAB_BITS);
}

double* exh_fluid_table(const exh_fluid* f) {
  double* t = (double*)malloc(sizeof(double) * (EXH_PTAB_STRIDE * EXH_PTAB_N + 1));
  if (!t) return NULL;
  /* 5-point Gauss-Legendre nodes and weights on [-1, 1] */
  static const double gx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0,
                               0.5384693101056831, 0.9061798459386640};
  static const double gw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                               0.4786286704993665, 0.2369268850561891};
  double phi = 0.0; /* from P = 1 Pa; shifted to phi(patm) = 0 below */
  for (int s = 0; s < EXH_PTAB_N; s++) {
    double x0 = seg_x(s), x1 = seg_x(s + 1), d;
    double dphi = 0.0; /* int dP/E over the segment (1/E is smooth: error ~1e-13) */
    for (int k = 0; k < 5; k++)
      dphi += gw[k] / air_modulus(f, 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * gx[k], &d);
    dphi *= 0.5 * (x1 - x0);
    /* P(t), t = (phi - phi0)/dphi: P, dP/dt = E dphi, d2P/dt2 = E dE/dP dphi^2 at both ends */
    double d0, d1, e0 = air_modulus(f, x0, &d0), e1 = air_modulus(f, x1, &d1);
    double y0 = x0, v0 = e0 * dphi, a0 = e0 * d0 * dphi * dphi;
    double y1 = x1, v1 = e1 * dphi, a1 = e1 * d1 * dphi * dphi;
    double c0 = y0, c1 = v0, c2 = 0.5 * a0;
    double A = y1 - (c0 + c1 + c2), B = v1 - (c1 + 2.0 * c2), C = a1 - 2.0 * c2;
    double* g = t + EXH_PTAB_STRIDE * s;
    g[0] = phi;
    g[1] = 1.0 / dphi;
    g[2] = c0;
    g[3] = c1;
    g[4] = c2;
    g[5] = 10.0 * A - 4.0 * B + 0.5 * C;
    g[6] = -15.0 * A + 7.0 * B - C;
    g[7] = 6.0 * A - 3.0 * B + 0.5 * C;
    phi += dphi;
  }
  t[EXH_PTAB_STRIDE * EXH_PTAB_N] = phi; /* the table's end */
  /* phi = 0 at atmospheric pressure: the potential of the table at patm */
  exh_fluid tmp = *f;
  tmp.ptab = t;
  double z = exh_fluid_phi(&tmp, 0.0);
  for (int s = 0; s < EXH_PTAB_N; s++) t[EXH_PTAB_STRIDE * s] -= z;
  t[EXH_PTAB_STRIDE * EXH_PTAB_N] -= z;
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
  if (P < 1.0) { /* below the table: constant, no slope */
    double d;
    *dbeta = 0.0;
    return air_modulus(f, 1.0, &d);
  }
  return air_modulus(f, P, dbeta);
}

/* P, dP/dt, d2P/dt2 of segment g at t */
static double seg_eval(const double* g, double t, double* d1, double* d2) {
  const double* c = g + 2;
  *d1 = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
  *d2 = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
  return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
}

/* below the table (P < 1 Pa absolute) P = exp(k (phi - phi_0)) Pa with k = E(1 Pa)/1 Pa
 * (E -> n P at vacuum); above it (P >= 2^32 Pa) P grows at the last end's modulus */
double exh_fluid_press_tab(const exh_fluid* f, double phi, int* hint, double* E, double* dE) {
  const double* t = f->ptab;
  const double lo = t[0], hi = t[EXH_PTAB_STRIDE * EXH_PTAB_N];
  double d1, d2;
  if (phi < lo) {
    seg_eval(t, 0.0, &d1, &d2);
    double k = d1 * t[1]; /* E(1 Pa)/(1 Pa) */
    double P = exp(k * (phi - lo));
    *E = k * P;
    *dE = k * *E;
    return P - f->patm;
  }
  if (phi >= hi) {
    const double* g = t + EXH_PTAB_STRIDE * (EXH_PTAB_N - 1);
    double P = seg_eval(g, 1.0, &d1, &d2);
    *E = d1 * g[1];
    *dE = 0.0;
    return P + *E * (phi - hi) - f->patm;
  }
  int s = hint ? *hint : -1;
  if (s < 0 || s >= EXH_PTAB_N) { /* bisection for the segment with phi0 <= phi */
    int a = 0, b = EXH_PTAB_N;
    while (b - a > 1) {
      int mid = (a + b) >> 1;
      if (t[EXH_PTAB_STRIDE * mid] <= phi) a = mid;
      else b = mid;
    }
    s = a;
  }
  while (s > 0 && phi < t[EXH_PTAB_STRIDE * s]) s--;
  while (s < EXH_PTAB_N - 1 && phi >= t[EXH_PTAB_STRIDE * (s + 1)]) s++;
  if (hint) *hint = s;
  /* phi lies in segment s now: the one evaluation of a segment, exh_fluid_press's inline */
  return exh_fluid_press(f, phi, &s, E, dE);
}

double exh_fluid_phi(const exh_fluid* f, double p) {
  if (f->alpha <= 0.0) {
    if (p >= f->pvap) return p / f->beta;
    double span = f->pvap + f->patm;
    double u = (p + f->patm) / span;
    if (!(u > 1e-40)) return -1e300;
    double u7 = u * u * u * u * u * u * u;
    return f->phivap + span / (7.0 * f->beta) * (1.0 - 1.0 / u7);
  }
  const double* t = f->ptab;
  double P = f->patm + p;
  double d1, d2;
  if (!(P > 0.0)) return -1e300;
  if (P < 1.0) {
    seg_eval(t, 0.0, &d1, &d2);
    return t[0] + log(P) / (d1 * t[1]);
  }
  if (P >= 0x1p32) {
    const double* g = t + EXH_PTAB_STRIDE * (EXH_PTAB_N - 1);
    double Pn = seg_eval(g, 1.0, &d1, &d2);
    return t[EXH_PTAB_STRIDE * EXH_PTAB_N] + (P - Pn) / (d1 * g[1]);
  }
  /* the segment from the bits of P (exponent, top mantissa bits), then P(t) = P solved for t
   * by Newton safeguarded by bisection (P(t) increases on [0, 1]) */
  int e = ilogb(P);
  int k = (int)((scalbn(P, -e) - 1.0) * (1 << EXH_PTAB_BITS));
  int s = (e << EXH_PTAB_BITS) + k;
  if (s >= EXH_PTAB_N) s = EXH_PTAB_N - 1;
  const double* g = t + EXH_PTAB_STRIDE * s;
  double a = 0.0, b = 1.0, x = 0.5;
  for (int it = 0; it < 100; it++) {
    double y = seg_eval(g, x, &d1, &d2) - P;
    if (y == 0.0) break;
    if (y < 0) a = x;
    else b = x;
    double xn = x - y / d1;
    if (!(xn > a && xn < b)) xn = 0.5 * (a + b);
    if (fabs(xn - x) <= 1e-17 || b - a <= 1e-16) {
      x = xn;
      break;
    }
    x = xn;
  }
  return g[0] + x / g[1];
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
