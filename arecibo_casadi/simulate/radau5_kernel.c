/* The adaptive Radau IIA loop of radau.AdaptiveRadau, in C: the same steps, the same decisions.
 *
 * Compiled by arecibo_casadi/simulate/radau_compiled.py together with the CasADi-generated C of the
 * right-hand side (the function RHS_NAME, defined before this file is included). Python keeps what is rare:
 * the Jacobian (CasADi's virtual machine, passed in as nonzeros) and the symbolic factorisation (a fill-reducing
 * symmetric order and the operation lists of LU without pivoting on the filled pattern). Everything done per
 * step or per Newton iteration is here: the three stage right-hand sides, the transformed residual, the real
 * and complex triangular solves, the error estimate, the step-size controller, the dense output.
 *
 * LU without pivoting: M = s I - J with Re s > 0 and J the structure's Jacobian; in the minimum-degree order the
 * solves agree with pivoted SuperLU to 1e-11 or better for h from 1e-5 to 2 s at 5 and 40 elements (measured).
 * An inexact solve would only slow simplified Newton (it is a preconditioner), never change its fixed point.
 *
 * Reference: E. Hairer, G. Wanner, Solving Ordinary Differential Equations II, section IV.8 (RADAU5).
 */
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef double _Complex cplx;

/* return codes of radau5_run */
#define RUN_DONE 0
#define RUN_NEED_JAC 1
#define RUN_MAX_STEPS 2
#define RUN_UNDERFLOW 3
#define RUN_UNDERFLOW_ERR 4
#define RUN_RHS_FAILED 5

/* integer state (ist) */
enum {
  I_N, I_NNZJ, I_NNZF, I_NOUT, I_K, I_HAVE_J, I_JAC_FRESH, I_HAVE_LU, I_HAVE_Z, I_FIRST, I_REJECTED,
  I_STEPS, I_MAX_STEPS, I_MAX_NEWTON,
  /* counters, as AdaptiveRadau.stats */
  C_STEPS, C_ACCEPTED, C_REJECTED, C_RHS, C_LU, C_NEWTON, C_NEWTON_FAIL, I_SIZE
};
/* real state (rst) */
enum {
  R_T, R_H, R_LU_H, R_T_END, R_RTOL, R_ATOL, R_HMAX, R_JAC_RATE, R_NEWTON_TOL, R_H_OLD, R_ERR,
  R_GAMMA, R_ALPHA, R_BETA, R_QUOT1, R_QUOT2, R_KINK_T0, R_KINK_DT, R_SIZE
};

/* constants of the method, filled by radau5_set_constants (from radau.py: one source of the numbers) */
static double Cn[3], AI[9], TM[9], TI[9], DDw[3];

void radau5_set_constants(const double* c, const double* a_inv, const double* t, const double* t_inv,
                          const double* dd) {
  memcpy(Cn, c, 3 * sizeof(double));
  memcpy(AI, a_inv, 9 * sizeof(double));
  memcpy(TM, t, 9 * sizeof(double));
  memcpy(TI, t_inv, 9 * sizeof(double));
  memcpy(DDw, dd, 3 * sizeof(double));
}

/* The symbolic factorisation (all int arrays from Python):
 * perm[n]: position i of the ordered system is state perm[i];
 * rowptr[n+1], col[nnzF], diag[n]: the filled pattern, CSR, columns ascending;
 * jmap[nnzJ]: where each Jacobian nonzero (CasADi's column-major order) lands in the filled pattern;
 * elim_row[n+1]: the eliminations of row i are elim_row[i] .. elim_row[i+1]; for each, elim_ik, elim_kk and
 * the updates upd_dst[u] -= l * upd_src[u] for u in elim_start[e] .. elim_start[e+1]: LU in row order (IKJ).
 * The factor keeps the inverses of the pivots on its diagonal. */
typedef struct {
  const long long *perm, *rowptr, *col, *diag, *jmap, *elim_row, *elim_ik, *elim_kk, *elim_start, *upd_dst, *upd_src;
} Pattern;

typedef struct {
  const double* P;      /* the ODE's parameters */
  const double** arg;   /* work of the generated function */
  double** res;
  long long* iw;
  double* w;
  long long* ist;
  double* rst;
} Rhs;

static int rhs(Rhs* r, const double* x, double t, double* out) {
  r->arg[0] = x;
  r->arg[1] = &t;
  r->arg[2] = r->P;
  r->res[0] = out;
  r->ist[C_RHS] += 1;
  return RHS_NAME((const casadi_real**)r->arg, (casadi_real**)r->res, (casadi_int*)r->iw, (casadi_real*)r->w, 0);
}

static void factorise_real(const Pattern* p, long long n, long long nnzj, long long nnzf,
                           const double* jac, double shift, double* a) {
  memset(a, 0, nnzf * sizeof(double));
  for (long long k = 0; k < nnzj; ++k) a[p->jmap[k]] -= jac[k];
  for (long long i = 0; i < n; ++i) a[p->diag[i]] += shift;
  for (long long i = 0; i < n; ++i) {
    for (long long e = p->elim_row[i]; e < p->elim_row[i + 1]; ++e) {
      double l = (a[p->elim_ik[e]] *= a[p->elim_kk[e]]);
      for (long long u = p->elim_start[e]; u < p->elim_start[e + 1]; ++u) a[p->upd_dst[u]] -= l * a[p->upd_src[u]];
    }
    a[p->diag[i]] = 1.0 / a[p->diag[i]]; /* row i is final: keep its pivot's inverse (multiplied, not divided) */
  }
}

static void factorise_cplx(const Pattern* p, long long n, long long nnzj, long long nnzf,
                           const double* jac, cplx shift, cplx* a) {
  for (long long k = 0; k < nnzf; ++k) a[k] = 0.0;
  for (long long k = 0; k < nnzj; ++k) a[p->jmap[k]] -= jac[k];
  for (long long i = 0; i < n; ++i) a[p->diag[i]] += shift;
  for (long long i = 0; i < n; ++i) {
    for (long long e = p->elim_row[i]; e < p->elim_row[i + 1]; ++e) {
      cplx l = (a[p->elim_ik[e]] *= a[p->elim_kk[e]]);
      for (long long u = p->elim_start[e]; u < p->elim_start[e + 1]; ++u) a[p->upd_dst[u]] -= l * a[p->upd_src[u]];
    }
    a[p->diag[i]] = 1.0 / a[p->diag[i]];
  }
}

/* x = M^-1 b (real), y a work vector of n */
static void solve_real(const Pattern* p, long long n, const double* a, const double* b, double* x, double* y) {
  for (long long i = 0; i < n; ++i) {
    double s = b[p->perm[i]];
    for (long long q = p->rowptr[i]; q < p->diag[i]; ++q) s -= a[q] * y[p->col[q]];
    y[i] = s;
  }
  for (long long i = n - 1; i >= 0; --i) {
    double s = y[i];
    for (long long q = p->diag[i] + 1; q < p->rowptr[i + 1]; ++q) s -= a[q] * y[p->col[q]];
    y[i] = s * a[p->diag[i]];
  }
  for (long long i = 0; i < n; ++i) x[p->perm[i]] = y[i];
}

static void solve_cplx(const Pattern* p, long long n, const cplx* a, const cplx* b, cplx* x, cplx* y) {
  for (long long i = 0; i < n; ++i) {
    cplx s = b[p->perm[i]];
    for (long long q = p->rowptr[i]; q < p->diag[i]; ++q) s -= a[q] * y[p->col[q]];
    y[i] = s;
  }
  for (long long i = n - 1; i >= 0; --i) {
    cplx s = y[i];
    for (long long q = p->diag[i] + 1; q < p->rowptr[i + 1]; ++q) s -= a[q] * y[p->col[q]];
    y[i] = s * a[p->diag[i]];
  }
  for (long long i = 0; i < n; ++i) x[p->perm[i]] = y[i];
}

/* Lagrange weights L_j(theta) of the collocation polynomial through (0, 0), (c_j, Z_j) */
static void dense_weights(double theta, double* L) {
  const double nodes[4] = {0.0, Cn[0], Cn[1], Cn[2]};
  for (int j = 1; j < 4; ++j) {
    double v = 1.0;
    for (int m = 0; m < 4; ++m)
      if (m != j) v *= (theta - nodes[m]) / (nodes[j] - nodes[m]);
    L[j - 1] = v;
  }
}

static double rms_scaled(const double* v, const double* scale, long long n, long long rows) {
  double s = 0.0;
  for (long long r = 0; r < rows; ++r)
    for (long long i = 0; i < n; ++i) {
      double q = v[r * n + i] / scale[i];
      s += q * q;
    }
  return sqrt(s / (double)(rows * n));
}

/* h, shortened so that no step from t crosses a kink of the right-hand side (times kink_t0 + j kink_dt, where a
   gust series' linear interpolation changes slope; none when kink_dt <= 0): the gap to the next kink is split
   into equal steps no longer than h. keep (> 0: the step of the LU factors in hand) is taken instead where it
   also splits the gap, is no longer than h and the split is within [quot1, quot2] of it, so that the LU is kept.
   A step over a kink would see an error of order h^2 instead of h^6 and be rejected (radau.to_kink). */
static double to_kink(double t, double h, double kink_t0, double kink_dt, double keep, double quot1, double quot2) {
  if (!(kink_dt > 0.0)) return h;
  const double next = kink_t0 + (floor((t - kink_t0) / kink_dt + 1e-9) + 1.0) * kink_dt;
  const double gap = next - t, split = gap / ceil(gap / h - 1e-9);
  if (keep > 0.0 && keep <= h * (1.0 + 1e-12) && split >= quot1 * keep && split <= quot2 * keep) {
    const double parts = gap / keep;
    if (fabs(parts - floor(parts + 0.5)) <= 1e-9 * parts) return keep;
  }
  return split;
}

/* Length of radau5_run's work array, in doubles: Z, dZ, F (3 n each), scale, xs, rw0, f1, errv, xnew, y, tmp (n
   each), rw1, dw1, yc (n complex each) and dw0 (n); the layout at the top of radau5_run */
long long radau5_work_size(long long n) { return 24 * n; }

/*
 * Integrate from (rst[R_T], x) to the output times t_out[ist[I_K] ...], writing out[:, k] (column k is
 * out + k * n). Returns RUN_DONE when every output is written, RUN_NEED_JAC when the Jacobian must be
 * (re)evaluated at the current (t, x) (Python puts its nonzeros in jac, sets I_HAVE_J = I_JAC_FRESH = 1 and
 * I_HAVE_LU = 0, and calls again), or an error code. All state lives in ist, rst, x, Z_last, f0 and the LU
 * arrays, so the loop can stop and resume anywhere a Jacobian is needed.
 *
 * Z_last (3 n): the last accepted stage increments (the predictor's data); f0 (n): f(t, x).
 */
int radau5_run(long long* ist, double* rst, const long long* const* pattern_arrays, const double* P,
               const double* jac, double* x, double* Z_last, double* f0, double* lu_r, double* lu_c,
               const double* t_out, double* out, double* work, long long* iw, double* w, const double** arg,
               double** res) {
  const long long n = ist[I_N], nnzj = ist[I_NNZJ], nnzf = ist[I_NNZF];
  const long long nout = ist[I_NOUT], max_newton = ist[I_MAX_NEWTON];
  Pattern pt = {pattern_arrays[0], pattern_arrays[1], pattern_arrays[2], pattern_arrays[3],
                pattern_arrays[4], pattern_arrays[5], pattern_arrays[6], pattern_arrays[7],
                pattern_arrays[8], pattern_arrays[9], pattern_arrays[10]};
  Rhs r = {P, arg, res, iw, w, ist, rst};
  const double rtol = rst[R_RTOL], atol = rst[R_ATOL], t_end = rst[R_T_END], h_max = rst[R_HMAX];
  const double jac_rate = rst[R_JAC_RATE], newton_tol = rst[R_NEWTON_TOL];
  const double kink_t0 = rst[R_KINK_T0], kink_dt = rst[R_KINK_DT];
  const double tiny = 2.2250738585072014e-308;
  const cplx ab = rst[R_ALPHA] + I * rst[R_BETA];
  double *Z = work, *dZ = Z + 3 * n, *F = dZ + 3 * n, *scale = F + 3 * n, *xs = scale + n, *rw0 = xs + n;
  double *f1 = rw0 + n, *errv = f1 + n, *xnew = errv + n, *y = xnew + n, *tmp = y + n;
  cplx *rw1 = (cplx*)(tmp + n), *dw1 = rw1 + n, *yc = dw1 + n;  /* 3 complex vectors = 6 n doubles */
  double *dw0 = (double*)(yc + n);                              /* n */
  cplx* luc = (cplx*)lu_c;
  double t = rst[R_T], h = rst[R_H];
  long long k = ist[I_K];

  while (k < nout) {
    if (!ist[I_HAVE_J]) {
      rst[R_T] = t;
      rst[R_H] = h;
      ist[I_K] = k;
      return RUN_NEED_JAC;
    }
    if (ist[I_STEPS] >= ist[I_MAX_STEPS]) {
      rst[R_T] = t;
      return RUN_MAX_STEPS;
    }
    ist[I_STEPS] += 1;
    if (!ist[I_HAVE_LU] || rst[R_LU_H] != h) {
      factorise_real(&pt, n, nnzj, nnzf, jac, rst[R_GAMMA] / h, lu_r);
      factorise_cplx(&pt, n, nnzj, nnzf, jac, ab / h, luc);
      ist[C_LU] += 2;
      ist[I_HAVE_LU] = 1;
      rst[R_LU_H] = h;
    }
    for (long long i = 0; i < n; ++i) scale[i] = atol + rtol * fabs(x[i]);
    /* the starting guess: zero, or the last step's collocation polynomial extrapolated (radau5.f) */
    if (!ist[I_HAVE_Z]) {
      memset(Z, 0, 3 * n * sizeof(double));
    } else {
      const double h_old = rst[R_H_OLD];
      for (int s = 0; s < 3; ++s) {
        double L[3];
        dense_weights(1.0 + Cn[s] * h / h_old, L);
        for (long long i = 0; i < n; ++i)
          Z[s * n + i] = L[0] * Z_last[i] + L[1] * Z_last[n + i] + L[2] * Z_last[2 * n + i] - Z_last[2 * n + i];
      }
    }
    /* simplified Newton on the transformed stage equations */
    int ok = 0;
    long long n_it = 0;
    double rate = 0.0, previous = -1.0, faccon = 1.0;
    for (long long it = 1; it <= max_newton; ++it) {
      n_it = it;
      for (int s = 0; s < 3; ++s) {
        for (long long i = 0; i < n; ++i) xs[i] = x[i] + Z[s * n + i];
        if (rhs(&r, xs, t + Cn[s] * h, F + s * n)) return RUN_RHS_FAILED;
      }
      /* residual_s = sum_j AI[s][j] Z_j / h - F_s; rw = -(T_INV @ residual): rw0 real, rw1 complex */
      for (long long i = 0; i < n; ++i) {
        double res3[3];
        for (int s = 0; s < 3; ++s)
          res3[s] = (AI[3 * s] * Z[i] + AI[3 * s + 1] * Z[n + i] + AI[3 * s + 2] * Z[2 * n + i]) / h - F[s * n + i];
        rw0[i] = -(TI[0] * res3[0] + TI[1] * res3[1] + TI[2] * res3[2]);
        rw1[i] = -((TI[3] * res3[0] + TI[4] * res3[1] + TI[5] * res3[2]) +
                   I * (TI[6] * res3[0] + TI[7] * res3[1] + TI[8] * res3[2]));
      }
      solve_real(&pt, n, lu_r, rw0, dw0, y);
      solve_cplx(&pt, n, luc, rw1, dw1, yc);
      /* dZ = real(T @ [dw0, dw1, conj(dw1)]) with T's complex columns stored as (re, im) pairs: see Python */
      int finite = 1;
      for (long long i = 0; i < n; ++i) {
        const double a = dw0[i], br = creal(dw1[i]), bi = cimag(dw1[i]);
        for (int s = 0; s < 3; ++s) {
          const double v = TM[3 * s] * a + TM[3 * s + 1] * br + TM[3 * s + 2] * bi;
          dZ[s * n + i] = v;
          if (!isfinite(v)) finite = 0;
        }
      }
      ist[C_NEWTON] += 1;
      if (!finite) {
        rate = INFINITY;
        break;
      }
      const double norm = rms_scaled(dZ, scale, n, 3);
      if (previous >= 0.0) {
        rate = previous > 0 ? norm / previous : 0.0;
        if (rate >= 0.99) break;
        faccon = rate / (1.0 - rate);
        if (pow(rate, (double)(max_newton - it)) / (1.0 - rate) * norm > newton_tol) break;
      }
      for (long long q = 0; q < 3 * n; ++q) Z[q] += dZ[q];
      previous = norm > tiny ? norm : tiny;
      if (faccon * norm <= newton_tol || norm == 0.0) {
        ok = 1;
        break;
      }
    }
    ist[C_STEPS] += 1;
    if (!ok) {
      ist[C_NEWTON_FAIL] += 1;
      if (ist[I_JAC_FRESH]) h *= 0.5; /* Newton fails with a Jacobian of this very state: a smaller step */
      ist[I_HAVE_J] = 0;
      ist[I_HAVE_Z] = 0;
      ist[I_REJECTED] = 1;
      if (h < 1e-14 * fmax(1.0, fabs(t))) {
        rst[R_T] = t;
        rst[R_H] = h;
        return RUN_UNDERFLOW;
      }
      continue;
    }
    for (long long i = 0; i < n; ++i) {
      xnew[i] = x[i] + Z[2 * n + i];
      scale[i] = atol + rtol * fmax(fabs(x[i]), fabs(xnew[i]));
    }
    /* the embedded error estimate, refined once after a rejection or at the first step */
    for (long long i = 0; i < n; ++i) {
      f1[i] = (DDw[0] * Z[i] + DDw[1] * Z[n + i] + DDw[2] * Z[2 * n + i]) / h;
      tmp[i] = f0[i] + f1[i];
    }
    solve_real(&pt, n, lu_r, tmp, errv, y);
    double err = rms_scaled(errv, scale, n, 1);
    if (err >= 1.0 && (ist[I_FIRST] || ist[I_REJECTED])) {
      for (long long i = 0; i < n; ++i) xs[i] = x[i] + errv[i];
      if (rhs(&r, xs, t, tmp)) return RUN_RHS_FAILED;
      for (long long i = 0; i < n; ++i) tmp[i] += f1[i];
      solve_real(&pt, n, lu_r, tmp, errv, y);
      err = rms_scaled(errv, scale, n, 1);
    }
    rst[R_ERR] = err;
    const double fac = 0.9 * (2.0 * max_newton + 1.0) / (2.0 * max_newton + (double)n_it);
    double quot = pow(fmax(err, 1e-10), 0.25) / fac;
    quot = fmax(0.25, fmin(5.0, quot));
    double h_new = fmin(h / quot, h_max);
    if (err < 1.0) {
      const double t_next = t + h;
      while (k < nout && t_out[k] <= t_next * (1 + 1e-14) + 1e-14) {
        double L[3];
        dense_weights((t_out[k] - t) / h, L);
        double* o = out + k * n;
        for (long long i = 0; i < n; ++i) o[i] = x[i] + L[0] * Z[i] + L[1] * Z[n + i] + L[2] * Z[2 * n + i];
        ++k;
      }
      ist[C_ACCEPTED] += 1;
      ist[I_JAC_FRESH] = 0;
      rst[R_H_OLD] = h;
      memcpy(Z_last, Z, 3 * n * sizeof(double));
      ist[I_HAVE_Z] = 1;
      memcpy(x, xnew, n * sizeof(double));
      t = t_next;
      if (rhs(&r, x, t, f0)) return RUN_RHS_FAILED;
      ist[I_FIRST] = 0;
      ist[I_REJECTED] = 0;
      if (rate > jac_rate) ist[I_HAVE_J] = 0; /* slow convergence: a new Jacobian for the next step */
      if (h_new / h >= rst[R_QUOT1] && h_new / h <= rst[R_QUOT2] && ist[I_HAVE_J]) h_new = h; /* keep the LU */
      h = t < t_end ? to_kink(t, fmin(h_new, t_end - t), kink_t0, kink_dt, ist[I_HAVE_J] ? h : 0.0, rst[R_QUOT1],
                              rst[R_QUOT2])
                    : h_new;
      if (h <= 0) break;
    } else {
      ist[C_REJECTED] += 1;
      ist[I_REJECTED] = 1;
      h = to_kink(t, ist[I_FIRST] ? 0.1 * h : h_new, kink_t0, kink_dt, 0.0, 0.0, 0.0);
      if (h < 1e-14 * fmax(1.0, fabs(t))) {
        rst[R_T] = t;
        rst[R_H] = h;
        return RUN_UNDERFLOW_ERR;
      }
      ist[I_HAVE_Z] = 0;
    }
  }
  rst[R_T] = t;
  rst[R_H] = h;
  ist[I_K] = k;
  return RUN_DONE;
}
