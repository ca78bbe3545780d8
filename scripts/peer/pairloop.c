/* The direct-gravity pair loop written by hand in C: the limit `larson bench
 * forces` is measured against (docs/speed-and-accuracy.md).
 *
 * Each unordered pair (i < j) once, Plummer-softened: with d = x_j - x_i and
 * r2 = |d|^2 + eps^2, a_i += m_j d / r2^(3/2) and a_j -= m_i d / r2^(3/2) (G = 1).
 * Accelerations only, no potential. Variants:
 *   f64_sym_c       plain C, vectorised by the compiler (`restrict` tells it
 *                   the sinks do not alias the sources);
 *   f64_sym_avx512  eight sources a 512-bit vector, 1/sqrt(r2) from vrsqrt14pd
 *                   and two Newton steps, the row's sums in vector accumulators,
 *                   j from i + 1 with a masked tail (built only with AVX-512F).
 * Each variant runs REPEATS times (default 25) and prints the best and median
 * CPU time a pair, in ns, and its largest relative error in |a| against a
 * long-double reference.
 *
 *   gcc -O3 -march=native -ffast-math -mprefer-vector-width=512 pairloop.c -lm -o pairloop
 *   cargo run --example plummer -- 1000 1 ic.csv && ./pairloop ic.csv 0.01 [REPEATS]
 *
 * IC file: CSV with a header naming at least mass, x, y, z (larson's IC format).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef __AVX512F__
#include <immintrin.h>
#endif

typedef struct { int n; double *m, *x, *y, *z; } Bodies;

static double *aligned(int n) {
  size_t bytes = ((size_t)(n + 8) * sizeof(double) + 63) / 64 * 64;
  double *p = aligned_alloc(64, bytes);
  if (!p) { fprintf(stderr, "out of memory\n"); exit(1); }
  memset(p, 0, bytes);
  return p;
}

static Bodies read_ic(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f) { fprintf(stderr, "cannot open %s\n", path); exit(2); }
  char line[4096];
  if (!fgets(line, sizeof line, f)) { fprintf(stderr, "%s: empty\n", path); exit(2); }
  int col[4] = {-1, -1, -1, -1}, c = 0;
  const char *want[4] = {"mass", "x", "y", "z"};
  for (char *tok = strtok(line, ",\r\n"); tok; tok = strtok(NULL, ",\r\n"), c++)
    for (int k = 0; k < 4; k++) if (!strcmp(tok, want[k])) col[k] = c;
  for (int k = 0; k < 4; k++)
    if (col[k] < 0) { fprintf(stderr, "%s: no column %s\n", path, want[k]); exit(2); }
  int cap = 1024;
  Bodies b = {0, malloc(cap * sizeof(double)), malloc(cap * sizeof(double)),
              malloc(cap * sizeof(double)), malloc(cap * sizeof(double))};
  while (fgets(line, sizeof line, f)) {
    if (b.n == cap) {
      cap *= 2;
      b.m = realloc(b.m, cap * sizeof(double)); b.x = realloc(b.x, cap * sizeof(double));
      b.y = realloc(b.y, cap * sizeof(double)); b.z = realloc(b.z, cap * sizeof(double));
    }
    double v[64]; int k = 0;
    for (char *tok = strtok(line, ",\r\n"); tok && k < 64; tok = strtok(NULL, ",\r\n")) v[k++] = atof(tok);
    b.m[b.n] = v[col[0]]; b.x[b.n] = v[col[1]]; b.y[b.n] = v[col[2]]; b.z[b.n] = v[col[3]];
    b.n++;
  }
  fclose(f);
  /* 64-byte-aligned copies, padded with massless bodies far away. */
  Bodies a = {b.n, aligned(b.n), aligned(b.n), aligned(b.n), aligned(b.n)};
  memcpy(a.m, b.m, b.n * sizeof(double)); memcpy(a.x, b.x, b.n * sizeof(double));
  memcpy(a.y, b.y, b.n * sizeof(double)); memcpy(a.z, b.z, b.n * sizeof(double));
  free(b.m); free(b.x); free(b.y); free(b.z);
  return a;
}

static void f64_sym_c(const Bodies *b, double eps2, double *restrict ax, double *restrict ay,
                      double *restrict az) {
  int n = b->n;
  const double *restrict x = b->x, *restrict y = b->y, *restrict z = b->z, *restrict m = b->m;
  memset(ax, 0, n * sizeof(double)); memset(ay, 0, n * sizeof(double)); memset(az, 0, n * sizeof(double));
  for (int i = 0; i < n; i++) {
    double xi = x[i], yi = y[i], zi = z[i], mi = m[i];
    double sx = 0, sy = 0, sz = 0;
    for (int j = i + 1; j < n; j++) {
      double dx = x[j] - xi, dy = y[j] - yi, dz = z[j] - zi;
      double r2 = dx * dx + dy * dy + dz * dz + eps2;
      double inv = 1.0 / sqrt(r2);
      double inv3 = inv * inv * inv;
      double sj = m[j] * inv3, si = mi * inv3;
      sx += sj * dx; sy += sj * dy; sz += sj * dz;
      ax[j] -= si * dx; ay[j] -= si * dy; az[j] -= si * dz;
    }
    ax[i] += sx; ay[i] += sy; az[i] += sz;
  }
}

#ifdef __AVX512F__
static void f64_sym_avx512(const Bodies *b, double eps2, double *ax, double *ay, double *az) {
  int n = b->n;
  memset(ax, 0, n * sizeof(double)); memset(ay, 0, n * sizeof(double)); memset(az, 0, n * sizeof(double));
  const __m512d e2 = _mm512_set1_pd(eps2), half = _mm512_set1_pd(0.5), three_half = _mm512_set1_pd(1.5);
  for (int i = 0; i < n; i++) {
    __m512d xi = _mm512_set1_pd(b->x[i]), yi = _mm512_set1_pd(b->y[i]), zi = _mm512_set1_pd(b->z[i]);
    __m512d mi = _mm512_set1_pd(b->m[i]);
    __m512d sx = _mm512_setzero_pd(), sy = _mm512_setzero_pd(), sz = _mm512_setzero_pd();
    for (int j = i + 1; j < n; j += 8) {
      __mmask8 k = n - j >= 8 ? 0xff : (__mmask8)((1u << (n - j)) - 1);
      __m512d dx = _mm512_sub_pd(_mm512_maskz_loadu_pd(k, b->x + j), xi);
      __m512d dy = _mm512_sub_pd(_mm512_maskz_loadu_pd(k, b->y + j), yi);
      __m512d dz = _mm512_sub_pd(_mm512_maskz_loadu_pd(k, b->z + j), zi);
      __m512d r2 = _mm512_fmadd_pd(dx, dx, _mm512_fmadd_pd(dy, dy, _mm512_fmadd_pd(dz, dz, e2)));
      __m512d y = _mm512_rsqrt14_pd(r2);
      __m512d hr2 = _mm512_mul_pd(half, r2);
      y = _mm512_mul_pd(y, _mm512_fnmadd_pd(hr2, _mm512_mul_pd(y, y), three_half));
      y = _mm512_mul_pd(y, _mm512_fnmadd_pd(hr2, _mm512_mul_pd(y, y), three_half));
      __m512d inv3 = _mm512_mul_pd(_mm512_mul_pd(y, y), y);
      __m512d sj = _mm512_mul_pd(_mm512_maskz_loadu_pd(k, b->m + j), inv3);
      __m512d si = _mm512_mul_pd(mi, inv3);
      sx = _mm512_fmadd_pd(sj, dx, sx); sy = _mm512_fmadd_pd(sj, dy, sy); sz = _mm512_fmadd_pd(sj, dz, sz);
      _mm512_mask_storeu_pd(ax + j, k, _mm512_fnmadd_pd(si, dx, _mm512_maskz_loadu_pd(k, ax + j)));
      _mm512_mask_storeu_pd(ay + j, k, _mm512_fnmadd_pd(si, dy, _mm512_maskz_loadu_pd(k, ay + j)));
      _mm512_mask_storeu_pd(az + j, k, _mm512_fnmadd_pd(si, dz, _mm512_maskz_loadu_pd(k, az + j)));
    }
    ax[i] += _mm512_reduce_add_pd(sx); ay[i] += _mm512_reduce_add_pd(sy); az[i] += _mm512_reduce_add_pd(sz);
  }
}
#endif

static double cpu_seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

typedef void (*Loop)(const Bodies *, double, double *, double *, double *);

static void run(const char *name, Loop loop, const Bodies *b, double eps2, int repeats,
                const long double *rx, const long double *ry, const long double *rz) {
  double *ax = aligned(b->n), *ay = aligned(b->n), *az = aligned(b->n);
  double *t = malloc(repeats * sizeof(double));
  double pairs = 0.5 * (double)b->n * (b->n - 1);
  for (int r = 0; r < repeats; r++) {
    double t0 = cpu_seconds();
    loop(b, eps2, ax, ay, az);
    t[r] = (cpu_seconds() - t0) / pairs * 1e9;
  }
  qsort(t, repeats, sizeof(double), cmp);
  double worst = 0;
  for (int i = 0; i < b->n; i++) {
    long double ex = ax[i] - rx[i], ey = ay[i] - ry[i], ez = az[i] - rz[i];
    long double norm = sqrtl(rx[i] * rx[i] + ry[i] * ry[i] + rz[i] * rz[i]);
    double rel = (double)(sqrtl(ex * ex + ey * ey + ez * ez) / norm);
    if (rel > worst) worst = rel;
  }
  printf("%-16s best %.3f ns/pair  median %.3f  max rel err %.1e\n", name, t[0], t[repeats / 2], worst);
  free(ax); free(ay); free(az); free(t);
}

int main(int argc, char **argv) {
  if (argc < 3) { fprintf(stderr, "usage: %s IC.csv EPS [REPEATS]\n", argv[0]); return 2; }
  Bodies b = read_ic(argv[1]);
  double eps = atof(argv[2]);
  int repeats = argc > 3 ? atoi(argv[3]) : 25;
  if (b.n < 2 || repeats < 1) { fprintf(stderr, "need N >= 2 and REPEATS >= 1\n"); return 2; }
  long double *rx = calloc(b.n, sizeof(long double)), *ry = calloc(b.n, sizeof(long double)),
              *rz = calloc(b.n, sizeof(long double));
  for (int i = 0; i < b.n; i++)
    for (int j = 0; j < b.n; j++) {
      if (i == j) continue;
      long double dx = (long double)b.x[j] - b.x[i], dy = (long double)b.y[j] - b.y[i],
                  dz = (long double)b.z[j] - b.z[i];
      long double r2 = dx * dx + dy * dy + dz * dz + (long double)eps * eps;
      long double s = b.m[j] / (r2 * sqrtl(r2));
      rx[i] += s * dx; ry[i] += s * dy; rz[i] += s * dz;
    }
  printf("N = %d, eps = %g, %d repeats, CPU time\n", b.n, eps, repeats);
  run("f64_sym_c", f64_sym_c, &b, eps * eps, repeats, rx, ry, rz);
#ifdef __AVX512F__
  run("f64_sym_avx512", f64_sym_avx512, &b, eps * eps, repeats, rx, ry, rz);
#else
  printf("f64_sym_avx512   not built (no AVX-512F on this compiler's target)\n");
#endif
  return 0;
}
