/* Sparse LU with a fixed pivot order on dense storage.
 *
 * The iteration matrix M = I - d h J of a hydraulic network has a fixed
 * structure (each node couples only to its neighbours). At build the
 * structure is ordered by minimum degree, its fill-in found symbolically, and
 * the elimination compiled into index lists; each factorisation then touches
 * only structural nonzeros. No pivoting: the pressure rows of M are
 * diagonally dominant (1 + d h G_ii / C_i against -d h G_ij / C_i) and the
 * other states couple weakly; a pivot that is not clearly nonzero fails the
 * factorisation and the solver retries with a smaller substep, where M -> I.
 * The factorisation also packs the factors into one contiguous array in the order the
 * solve reads them: L below the diagonal, U above it, the inverse pivots; that array is
 * what the solve uses and what the state keeps between steps.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

void exh_lu_free(exh_lu* lu) {
  free(lu->perm);
  free(lu->pos);
  free(lu->lstart);
  free(lu->li);
  free(lu->lk);
  free(lu->ustart);
  free(lu->uj);
  free(lu->loff);
  free(lu->uoff);
  free(lu->doff);
  free(lu->xstart);
  free(lu->xtgt);
  free(lu->xsrc);
  memset(lu, 0, sizeof *lu);
}

int exh_lu_plan(exh_lu* lu, int n, const unsigned char* pattern) {
  memset(lu, 0, sizeof *lu);
  lu->n = n;
  size_t nn = (size_t)n * (size_t)n;
  unsigned char* g = (unsigned char*)calloc(nn, 1);   /* symmetric elimination graph */
  unsigned char* done = (unsigned char*)calloc((size_t)n, 1);
  unsigned char* p = (unsigned char*)calloc(nn, 1);   /* permuted structure with fill */
  lu->perm = (int*)malloc(sizeof(int) * (size_t)n);
  int* inv = (int*)malloc(sizeof(int) * (size_t)n);
  if (!g || !done || !p || !lu->perm || !inv) goto fail;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      if (pattern[i * n + j] || pattern[j * n + i]) g[i * n + j] = 1;
  /* minimum degree, ties broken by index (deterministic) */
  for (int k = 0; k < n; k++) {
    int best = -1, bd = n + 1;
    for (int i = 0; i < n; i++) {
      if (done[i]) continue;
      int d = 0;
      for (int j = 0; j < n; j++) d += (j != i && !done[j] && g[i * n + j]);
      if (d < bd) { bd = d; best = i; }
    }
    lu->perm[k] = best;
    done[best] = 1;
    for (int a = 0; a < n; a++) {
      if (done[a] || !g[best * n + a]) continue;
      for (int b = 0; b < n; b++)
        if (!done[b] && g[best * n + b]) g[a * n + b] = 1;
    }
  }
  for (int k = 0; k < n; k++) inv[lu->perm[k]] = k;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      if (pattern[i * n + j]) p[inv[i] * n + inv[j]] = 1;
  /* symbolic elimination */
  for (int k = 0; k < n; k++)
    for (int i = k + 1; i < n; i++) {
      if (!p[i * n + k]) continue;
      for (int j = k + 1; j < n; j++)
        if (p[k * n + j]) p[i * n + j] = 1;
    }
  int nnz = 0, nl = 0, nu = 0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      if (p[i * n + j]) {
        nnz++;
        if (i > j) nl++;
        if (j > i) nu++;
      }
  lu->nnz = nnz;
  lu->pos = (int*)malloc(sizeof(int) * (size_t)(nnz ? nnz : 1));
  lu->lstart = (int*)malloc(sizeof(int) * (size_t)(n + 1));
  lu->ustart = (int*)malloc(sizeof(int) * (size_t)(n + 1));
  lu->li = (int*)malloc(sizeof(int) * (size_t)(nl ? nl : 1));
  lu->lk = (int*)malloc(sizeof(int) * (size_t)(nl ? nl : 1));
  lu->uj = (int*)malloc(sizeof(int) * (size_t)(nu ? nu : 1));
  if (!lu->pos || !lu->lstart || !lu->ustart || !lu->li || !lu->lk || !lu->uj) goto fail;
  int c = 0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      if (p[i * n + j]) lu->pos[c++] = lu->perm[i] * n + lu->perm[j];
  nl = nu = 0;
  for (int k = 0; k < n; k++) {
    lu->lstart[k] = nl;
    for (int i = k + 1; i < n; i++)
      if (p[i * n + k]) {
        lu->lk[nl] = k;
        lu->li[nl++] = i;
      }
    lu->ustart[k] = nu;
    for (int j = k + 1; j < n; j++)
      if (p[k * n + j]) lu->uj[nu++] = j;
  }
  lu->lstart[n] = nl;
  lu->ustart[n] = nu;
  lu->loff = (int*)malloc(sizeof(int) * (size_t)(nl ? nl : 1));
  lu->uoff = (int*)malloc(sizeof(int) * (size_t)(nu ? nu : 1));
  lu->doff = (int*)malloc(sizeof(int) * (size_t)n);
  if (!lu->loff || !lu->uoff || !lu->doff) goto fail;
  for (int k = 0; k < n; k++) {
    lu->doff[k] = lu->perm[k] * n + lu->perm[k];
    for (int t = lu->lstart[k]; t < lu->lstart[k + 1]; t++)
      lu->loff[t] = lu->perm[lu->li[t]] * n + lu->perm[k];
    for (int t = lu->ustart[k]; t < lu->ustart[k + 1]; t++)
      lu->uoff[t] = lu->perm[k] * n + lu->perm[lu->uj[t]];
  }
  /* the eliminations as one list: L entry t (row li, pivot k) updates row li at every
   * column of pivot k's U entries */
  int nx = 0;
  for (int k = 0; k < n; k++)
    nx += (lu->lstart[k + 1] - lu->lstart[k]) * (lu->ustart[k + 1] - lu->ustart[k]);
  lu->xstart = (int*)malloc(sizeof(int) * (size_t)(nl + 1));
  lu->xtgt = (int*)malloc(sizeof(int) * (size_t)(nx ? nx : 1));
  lu->xsrc = (int*)malloc(sizeof(int) * (size_t)(nx ? nx : 1));
  if (!lu->xstart || !lu->xtgt || !lu->xsrc) goto fail;
  nx = 0;
  for (int k = 0; k < n; k++)
    for (int t = lu->lstart[k]; t < lu->lstart[k + 1]; t++) {
      lu->xstart[t] = nx;
      for (int s = lu->ustart[k]; s < lu->ustart[k + 1]; s++) {
        lu->xtgt[nx] = lu->perm[lu->li[t]] * n + lu->perm[lu->uj[s]];
        lu->xsrc[nx] = lu->uoff[s];
        nx++;
      }
    }
  lu->xstart[nl] = nx;
  free(g);
  free(done);
  free(p);
  free(inv);
  return 0;
fail:
  free(g);
  free(done);
  free(p);
  free(inv);
  exh_lu_free(lu);
  return -1;
}

int exh_lu_factor(const exh_lu* lu, double* a, double* v) {
  const int n = lu->n, nl = lu->lstart[n], nu = lu->ustart[n];
  const int *xstart = lu->xstart, *xtgt = lu->xtgt, *xsrc = lu->xsrc, *loff = lu->loff;
  const int* uoff = lu->uoff;
  for (int k = 0; k < n; k++) {
    const double piv = a[lu->doff[k]];
    if (!(fabs(piv) > 1e-300) || !isfinite(piv)) return -1;
    const double ipiv = 1.0 / piv;
    /* row k of U is final once the pivots before k are eliminated: pack it */
    for (int t = lu->ustart[k]; t < lu->ustart[k + 1]; t++) v[nl + t] = a[uoff[t]];
    v[nl + nu + k] = ipiv;
    for (int t = lu->lstart[k]; t < lu->lstart[k + 1]; t++) {
      const double l = (a[loff[t]] *= ipiv);
      v[t] = l;
      if (l == 0.0) continue;
      for (int x = xstart[t]; x < xstart[t + 1]; x++) a[xtgt[x]] -= l * a[xsrc[x]];
    }
  }
  return 0;
}

void exh_lu_solve_pivoted(const exh_lu* lu, const double* v, double* z) {
  const int n = lu->n;
  const int* li = lu->li;
  const int* uj = lu->uj;
  const double* lv = v;
  const double* uv = v + lu->lstart[n];
  const double* idg = uv + lu->ustart[n];
  const int* lk = lu->lk;
  const int nl = lu->lstart[n];
  /* L entries in pivot order: z[lk[t]] is final when entry t reads it */
  for (int t = 0; t < nl; t++) z[li[t]] -= lv[t] * z[lk[t]];
  for (int k = n - 1; k >= 0; k--) {
    double s = z[k];
    for (int t = lu->ustart[k]; t < lu->ustart[k + 1]; t++) s -= uv[t] * z[uj[t]];
    z[k] = s * idg[k];
  }
}
