"""A compiled kernel for closed-loop LQR pole maps (C, OpenMP over configurations).

Per configuration, from the rows of the design plant and the mass and
stiffness matrices: the Hamiltonian ``[[A, -B R^-1 B^T], [-Q, -A^T]]``
balanced by powers of 2, reduced to Hessenberg form (Householder), its
eigenvalues by Francis double-shift QR, the ``n`` with the smallest real
parts (the closed-loop poles), the eigenvectors of those with ``Im >= 0`` by
inverse iteration, the clamped modes (Cholesky and Jacobi) and the mode
scores of :func:`flexmodel.control.mode_scores`.  A point where QR does not
converge or M is not positive definite is flagged, and
:mod:`flexmodel.maps` computes it by the numpy path instead.  Without a
working C compiler :func:`modes_kernel` returns None.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

from .compiled import CFLAGS, build_library, compiler_available

__all__ = ["ModesKernel", "modes_kernel", "MODES_CFLAGS"]


_MODES_SOURCE = r"""
#include <complex.h>
#include <float.h>
#include <math.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#define NS {n}          /* states of the design plant */
#define NH (2 * NS)     /* size of the Hamiltonian */
#define NQ {nq}         /* coordinates */
#define NJ {nj}         /* joints (inputs) */
#define NM {m}          /* elastic coordinates (modes) */
typedef double complex cplx;

/* diagonal similarity by powers of 2 (exact), EISPACK balanc without permutations */
static void fm_balance(double a[NH][NH], double d[NH]) {{
    int i, j, done = 0;
    for (i = 0; i < NH; ++i) d[i] = 1.0;
    while (!done) {{
        done = 1;
        for (i = 0; i < NH; ++i) {{
            double c = 0.0, r = 0.0, f = 1.0, g, s;
            for (j = 0; j < NH; ++j)
                if (j != i) {{ c += fabs(a[j][i]); r += fabs(a[i][j]); }}
            if (c == 0.0 || r == 0.0) continue;
            g = r / 2.0; s = c + r;
            while (c < g) {{ f *= 2.0; c *= 4.0; }}
            g = r * 2.0;
            while (c > g) {{ f /= 2.0; c /= 4.0; }}
            if ((c + r) / f < 0.95 * s) {{
                done = 0; d[i] *= f; g = 1.0 / f;
                for (j = 0; j < NH; ++j) a[i][j] *= g;
                for (j = 0; j < NH; ++j) a[j][i] *= f;
            }}
        }}
    }}
}}

/* Householder reduction to upper Hessenberg form, reflectors kept in v, tau */
static void fm_hessenberg(double a[NH][NH], double v[NH][NH], double tau[NH]) {{
    int i, j, k;
    for (k = 0; k < NH - 2; ++k) {{
        double scale = 0.0, nrm2 = 0.0, x0, alpha;
        for (i = k + 1; i < NH; ++i) scale += fabs(a[i][k]);
        tau[k] = 0.0;
        if (scale == 0.0) continue;
        for (i = k + 1; i < NH; ++i) {{ v[k][i] = a[i][k] / scale; nrm2 += v[k][i] * v[k][i]; }}
        x0 = v[k][k + 1];
        alpha = x0 > 0 ? -sqrt(nrm2) : sqrt(nrm2);
        v[k][k + 1] = x0 - alpha;
        tau[k] = 1.0 / (nrm2 - x0 * alpha);  /* 2 / (v^T v) */
        for (j = k + 1; j < NH; ++j) {{
            double s = 0.0;
            for (i = k + 1; i < NH; ++i) s += v[k][i] * a[i][j];
            s *= tau[k];
            for (i = k + 1; i < NH; ++i) a[i][j] -= s * v[k][i];
        }}
        a[k + 1][k] = alpha * scale;
        for (i = k + 2; i < NH; ++i) a[i][k] = 0.0;
        for (i = 0; i < NH; ++i) {{
            double s = 0.0;
            for (j = k + 1; j < NH; ++j) s += a[i][j] * v[k][j];
            s *= tau[k];
            for (j = k + 1; j < NH; ++j) a[i][j] -= s * v[k][j];
        }}
    }}
}}

/* eigenvalues of an upper Hessenberg matrix: Francis double-shift QR (EISPACK
   hqr).  The spectrum of a Hamiltonian matrix is symmetric about the imaginary
   axis: after each deflation the mirrored eigenvalues are tried as the shifts
   of the next two iterations (then Wilkinson's), which usually deflates them
   at once. */
static int fm_hqr(double a[NH][NH], double wr[NH], double wi[NH]) {{
    int nn, m, l, k, j, its, i, mmin, pend = 0, used = 0, f0;
    double z = 0, y, x, w, v, u, t, s, r = 0, q = 0, p = 0, anorm = 0.0;
    double px = 0, py = 0, pw = 0;  /* pending shifts, as x, y, w (before t) */
    for (i = 0; i < NH; ++i)
        for (j = i > 0 ? i - 1 : 0; j < NH; ++j) anorm += fabs(a[i][j]);
    nn = NH - 1;
    t = 0.0;
    while (nn >= 0) {{
        its = 0;
        do {{
            for (l = nn; l >= 1; l--) {{
                s = fabs(a[l - 1][l - 1]) + fabs(a[l][l]);
                if (s == 0.0) s = anorm;
                if (fabs(a[l][l - 1]) + s == s) {{ a[l][l - 1] = 0.0; break; }}
            }}
            x = a[nn][nn];
            f0 = nn;
            if (l == nn) {{
                wr[nn] = x + t; wi[nn--] = 0.0;
            }} else {{
                y = a[nn - 1][nn - 1];
                w = a[nn][nn - 1] * a[nn - 1][nn];
                if (l == nn - 1) {{
                    p = 0.5 * (y - x);
                    q = p * p + w;
                    z = sqrt(fabs(q));
                    x += t;
                    if (q >= 0.0) {{
                        z = p + (p >= 0 ? z : -z);
                        wr[nn - 1] = wr[nn] = x + z;
                        if (z != 0.0) wr[nn] = x - w / z;
                        wi[nn - 1] = wi[nn] = 0.0;
                    }} else {{
                        wr[nn - 1] = wr[nn] = x + p;
                        wi[nn - 1] = z; wi[nn] = -z;
                    }}
                    nn -= 2;
                }} else {{
                    if (its == 60) return 1;
                    if (its == 10 || its == 20 || its == 40) {{  /* exceptional shifts */
                        t += x;
                        for (i = 0; i <= nn; ++i) a[i][i] -= x;
                        s = fabs(a[nn][nn - 1]) + fabs(a[nn - 1][nn - 2]);
                        y = x = 0.75 * s;
                        w = -0.4375 * s * s;
                    }} else if (pend && its < 2) {{  /* the mirrored eigenvalues */
                        x = px - t; y = py - t; w = pw;
                        used = 1;
                    }}
                    ++its;
                    for (m = nn - 2; m >= l; m--) {{
                        z = a[m][m];
                        r = x - z;
                        s = y - z;
                        p = (r * s - w) / a[m + 1][m] + a[m][m + 1];
                        q = a[m + 1][m + 1] - z - r - s;
                        r = a[m + 2][m + 1];
                        s = 1.0 / (fabs(p) + fabs(q) + fabs(r));
                        p *= s; q *= s; r *= s;
                        if (m == l) break;
                        u = fabs(a[m][m - 1]) * (fabs(q) + fabs(r));
                        v = fabs(p) * (fabs(a[m - 1][m - 1]) + fabs(z) + fabs(a[m + 1][m + 1]));
                        if (u + v == v) break;
                    }}
                    for (i = m + 2; i <= nn; ++i) {{
                        a[i][i - 2] = 0.0;
                        if (i != m + 2) a[i][i - 3] = 0.0;
                    }}
                    for (k = m; k <= nn - 1; ++k) {{
                        if (k != m) {{
                            p = a[k][k - 1];
                            q = a[k + 1][k - 1];
                            r = 0.0;
                            if (k != nn - 1) r = a[k + 2][k - 1];
                            if ((x = fabs(p) + fabs(q) + fabs(r)) != 0.0) {{
                                const double xi = 1.0 / x;
                                p *= xi; q *= xi; r *= xi;
                            }}
                        }}
                        s = sqrt(p * p + q * q + r * r);
                        if (p < 0) s = -s;
                        if (s != 0.0) {{
                            if (k == m) {{
                                if (l != m) a[k][k - 1] = -a[k][k - 1];
                            }} else {{
                                a[k][k - 1] = -s * x;
                            }}
                            p += s;
                            {{
                                const double si = 1.0 / s, pinv = 1.0 / p;
                                x = p * si; y = q * si; z = r * si;
                                q *= pinv; r *= pinv;
                            }}
                            if (k != nn - 1) {{
                                double* restrict a0 = a[k];
                                double* restrict a1 = a[k + 1];
                                double* restrict a2 = a[k + 2];
                                for (j = k; j <= nn; ++j) {{
                                    const double pj = a0[j] + q * a1[j] + r * a2[j];
                                    a2[j] -= pj * z; a1[j] -= pj * y; a0[j] -= pj * x;
                                }}
                                mmin = nn < k + 3 ? nn : k + 3;
                                for (i = l; i <= mmin; ++i) {{
                                    double* restrict ai = a[i] + k;
                                    const double pi = x * ai[0] + y * ai[1] + z * ai[2];
                                    ai[2] -= pi * r; ai[1] -= pi * q; ai[0] -= pi;
                                }}
                            }} else {{
                                double* restrict a0 = a[k];
                                double* restrict a1 = a[k + 1];
                                for (j = k; j <= nn; ++j) {{
                                    const double pj = a0[j] + q * a1[j];
                                    a1[j] -= pj * y; a0[j] -= pj * x;
                                }}
                                for (i = l; i <= nn; ++i) {{
                                    double* restrict ai = a[i] + k;
                                    const double pi = x * ai[0] + y * ai[1];
                                    ai[1] -= pi * q; ai[0] -= pi;
                                }}
                            }}
                        }}
                    }}
                }}
            }}
            if (nn < f0) {{  /* deflated: queue the mirror (unless found with it) */
                if (used) {{
                    pend = 0;
                }} else if (nn == f0 - 1) {{
                    pend = 1; px = py = -wr[f0]; pw = 0.0;
                }} else if (wi[f0] != 0.0) {{
                    pend = 1; px = py = -wr[f0]; pw = -wi[f0] * wi[f0];
                }} else if (fabs(wr[f0] + wr[f0 - 1]) <= 1e-8 * fabs(wr[f0])) {{
                    pend = 0;  /* lam and -lam */
                }} else {{
                    pend = 1; px = -wr[f0]; py = -wr[f0 - 1]; pw = 0.0;
                }}
                used = 0;
                its = 0;
            }}
        }} while (l < nn - 1);
    }}
    return 0;
}}

static inline double fm_n1(cplx z) {{ return fabs(creal(z)) + fabs(cimag(z)); }}

/* 1 / z without the library's complex division (z of moderate size) */
static inline cplx fm_inv(cplx z) {{
    const double a = creal(z), b = cimag(z);
    if (fabs(a) >= fabs(b)) {{
        const double r = b / a, d = a + b * r;
        return (1.0 - I * r) / d;
    }} else {{
        const double r = a / b, d = a * r + b;
        return (r - I * 1.0) / d;
    }}
}}

/* eigenvector of the Hessenberg h for the eigenvalue lam: inverse iteration */
static void fm_invit(const double h[NH][NH], cplx lam, double hnorm, cplx y[NH]) {{
    cplx u[NH][NH], l[NH], di[NH];
    int piv[NH], i, j, k, it;
    const double eps3 = hnorm * DBL_EPSILON;
    for (i = 0; i < NH; ++i)
        for (j = i > 0 ? i - 1 : 0; j < NH; ++j) u[i][j] = h[i][j] - (i == j ? lam : 0.0);
    for (k = 0; k < NH - 1; ++k) {{
        piv[k] = fm_n1(u[k + 1][k]) > fm_n1(u[k][k]);
        if (piv[k])
            for (j = k; j < NH; ++j) {{ cplx tmp = u[k][j]; u[k][j] = u[k + 1][j]; u[k + 1][j] = tmp; }}
        if (u[k][k] == 0.0) u[k][k] = eps3;
        di[k] = fm_inv(u[k][k]);
        l[k] = u[k + 1][k] * di[k];
        for (j = k + 1; j < NH; ++j) u[k + 1][j] -= l[k] * u[k][j];
    }}
    if (u[NH - 1][NH - 1] == 0.0) u[NH - 1][NH - 1] = eps3;
    di[NH - 1] = fm_inv(u[NH - 1][NH - 1]);
    for (i = 0; i < NH; ++i) y[i] = eps3;
    for (it = 0; it < 2; ++it) {{
        double mx = 0.0;
        if (it > 0)
            for (k = 0; k < NH - 1; ++k) {{
                if (piv[k]) {{ cplx tmp = y[k]; y[k] = y[k + 1]; y[k + 1] = tmp; }}
                y[k + 1] -= l[k] * y[k];
            }}
        for (i = NH - 1; i >= 0; --i) {{
            cplx s = y[i];
            for (j = i + 1; j < NH; ++j) s -= u[i][j] * y[j];
            y[i] = s * di[i];
        }}
        for (i = 0; i < NH; ++i) if (fm_n1(y[i]) > mx) mx = fm_n1(y[i]);
        mx = 1.0 / mx;
        for (i = 0; i < NH; ++i) y[i] *= mx;
    }}
}}

/* symmetric eigenproblem (cyclic Jacobi), eigenvalues ascending, vectors in columns */
static void fm_jacobi(double a[NM][NM], double lam[NM], double u[NM][NM]) {{
    int i, j, k, sweep;
    for (i = 0; i < NM; ++i) for (j = 0; j < NM; ++j) u[i][j] = i == j;
    for (sweep = 0; sweep < 60; ++sweep) {{
        double off = 0.0, dg = 0.0;
        for (i = 0; i < NM; ++i) {{
            dg += a[i][i] * a[i][i];
            for (j = i + 1; j < NM; ++j) off += a[i][j] * a[i][j];
        }}
        if (off == 0.0 || off < 1e-40 * dg) break;
        for (i = 0; i < NM; ++i)
            for (j = i + 1; j < NM; ++j) {{
                double th, t, c, s;
                if (a[i][j] == 0.0) continue;
                th = (a[j][j] - a[i][i]) / (2.0 * a[i][j]);
                t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
                c = 1.0 / sqrt(t * t + 1.0); s = t * c;
                for (k = 0; k < NM; ++k) {{
                    double x = a[k][i], y = a[k][j];
                    a[k][i] = c * x - s * y; a[k][j] = s * x + c * y;
                }}
                for (k = 0; k < NM; ++k) {{
                    double x = a[i][k], y = a[j][k];
                    a[i][k] = c * x - s * y; a[j][k] = s * x + c * y;
                }}
                for (k = 0; k < NM; ++k) {{
                    double x = u[k][i], y = u[k][j];
                    u[k][i] = c * x - s * y; u[k][j] = s * x + c * y;
                }}
            }}
    }}
    for (i = 0; i < NM; ++i) lam[i] = a[i][i];
    for (i = 1; i < NM; ++i)  /* insertion sort, ascending */
        for (j = i; j > 0 && lam[j] < lam[j - 1]; --j) {{
            double t = lam[j]; lam[j] = lam[j - 1]; lam[j - 1] = t;
            for (k = 0; k < NM; ++k) {{ t = u[k][j]; u[k][j] = u[k][j - 1]; u[k][j - 1] = t; }}
        }}
}}

/* lower Cholesky factor of the p x p block of a (stride NQ, column-major) at (o, o) */
static int fm_chol(const double* mq, int o, int p, double L[NQ][NQ]) {{
    int i, j, k;
    for (i = 0; i < p; ++i)
        for (j = 0; j <= i; ++j) {{
            double s = mq[(o + j) * NQ + o + i];
            for (k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
            if (i == j) {{
                if (!(s > 0)) return 1;
                L[i][i] = sqrt(s);
            }} else {{
                L[i][j] = s / L[j][j];
            }}
        }}
    return 0;
}}

/* one configuration: status 0, or nonzero for the general path */
static int fm_point(const double* f, const double* Q, const double* Rinv,
                    double* pol, double* sc, double* rh) {{
    const double* Af = f;              /* column-major n x n */
    const double* Bf = f + NS * NS;    /* n x nj */
    const double* Mf = Bf + NS * NJ;   /* nq x nq */
    const double* Kf = Mf + NQ * NQ;   /* nq x nq */
    double H[NH][NH], Hh[NH][NH], V[NH][NH], tau[NH], D[NH], wr[NH], wi[NH], hnorm = 0.0;
    double L[NQ][NQ], Li[NM][NM], S[NM][NM], U[NM][NM], lamc[NM], phi[NM][NM], T[NM][NM];
    int idx[NH], i, j, a, b, k;
    for (i = 0; i < NS; ++i)
        for (j = 0; j < NS; ++j) {{
            double g = 0.0;
            for (a = 0; a < NJ; ++a)
                for (b = 0; b < NJ; ++b) g += Bf[a * NS + i] * Rinv[b * NJ + a] * Bf[b * NS + j];
            H[i][j] = Af[j * NS + i];
            H[i][NS + j] = -g;
            H[NS + i][j] = -Q[j * NS + i];
            H[NS + i][NS + j] = -Af[i * NS + j];
        }}
    fm_balance(H, D);
    fm_hessenberg(H, V, tau);
    memcpy(Hh, H, sizeof(H));
    for (i = 0; i < NH; ++i)
        for (j = i > 0 ? i - 1 : 0; j < NH; ++j) hnorm += fabs(Hh[i][j]);
    if (fm_hqr(H, wr, wi)) return 1;
    for (i = 0; i < NH; ++i) idx[i] = i;
    for (i = 1; i < NH; ++i)  /* by real part, ascending: the stable half first */
        for (j = i; j > 0 && wr[idx[j]] < wr[idx[j - 1]]; --j) {{ k = idx[j]; idx[j] = idx[j - 1]; idx[j - 1] = k; }}
    /* clamped modes: M22 = L L^T, Li = L^-1, Li K22 Li^T = U diag(lamc) U^T, phi = Li^T U */
    if (fm_chol(Mf, NJ, NM, L)) return 2;
    for (j = 0; j < NM; ++j)
        for (i = 0; i < NM; ++i) {{
            double s = i == j ? 1.0 : 0.0;
            if (i < j) {{ Li[i][j] = 0.0; continue; }}
            for (k = j; k < i; ++k) s -= L[i][k] * Li[k][j];
            Li[i][j] = s / L[i][i];
        }}
    for (i = 0; i < NM; ++i)
        for (j = 0; j < NM; ++j) {{
            double s = 0.0;
            for (k = 0; k < NM; ++k) s += Kf[(NJ + k) * NQ + NJ + i] * Li[j][k];
            T[i][j] = s;  /* K22 Li^T */
        }}
    for (i = 0; i < NM; ++i)
        for (j = 0; j < NM; ++j) {{
            double s = 0.0;
            for (k = 0; k < NM; ++k) s += Li[i][k] * T[k][j];
            S[i][j] = s;
        }}
    for (i = 0; i < NM; ++i)
        for (j = i + 1; j < NM; ++j) S[i][j] = S[j][i] = 0.5 * (S[i][j] + S[j][i]);
    fm_jacobi(S, lamc, U);
    for (i = 0; i < NM; ++i)
        for (j = 0; j < NM; ++j) {{
            double s = 0.0;
            for (k = 0; k < NM; ++k) s += Li[k][i] * U[k][j];
            phi[i][j] = s;
        }}
    {{  /* rho_i = r_i^T M11^-1 r_i, r = M12 phi */
        double L1[NQ][NQ];
        if (fm_chol(Mf, 0, NJ, L1)) return 2;
        for (i = 0; i < NM; ++i) {{
            double r[NJ], s = 0.0;
            for (a = 0; a < NJ; ++a) {{
                double t = 0.0;
                for (k = 0; k < NM; ++k) t += Mf[(NJ + k) * NQ + a] * phi[k][i];
                for (b = 0; b < a; ++b) t -= L1[a][b] * r[b];
                r[a] = t / L1[a][a];
                s += r[a] * r[a];
            }}
            rh[i] = s;
        }}
    }}
    for (k = 0; k < NS; ++k) {{
        const int e = idx[k];
        const double re = wr[e], im = wi[e], mag = hypot(re, im);
        pol[2 * k] = re; pol[2 * k + 1] = im;
        if (!(im >= -1e-12 * mag)) {{
            for (i = 0; i < NM; ++i) sc[i * NS + k] = -INFINITY;
            continue;
        }}
        {{
            cplx y[NH], vq[NQ], eta;
            double kin = 0.0, strain = 0.0, den;
            fm_invit((const double (*)[NH])Hh, re + I * im, hnorm, y);
            for (a = NH - 3; a >= 0; --a) {{
                cplx s = 0.0;
                if (tau[a] == 0.0) continue;
                for (i = a + 1; i < NH; ++i) s += V[a][i] * y[i];
                s *= tau[a];
                for (i = a + 1; i < NH; ++i) y[i] -= s * V[a][i];
            }}
            for (i = 0; i < NQ; ++i) vq[i] = D[i] * y[i];
            for (i = 0; i < NQ; ++i)
                for (j = 0; j < NQ; ++j) kin += creal(conj(vq[i]) * Mf[j * NQ + i] * vq[j]);
            kin *= mag * mag;
            for (i = NJ; i < NQ; ++i)
                for (j = NJ; j < NQ; ++j) strain += creal(conj(vq[i]) * Kf[j * NQ + i] * vq[j]);
            den = kin + strain > 1e-300 ? kin + strain : 1e-300;
            for (i = 0; i < NM; ++i) {{
                eta = 0.0;
                for (j = 0; j < NM; ++j)
                    for (b = 0; b < NM; ++b) eta += phi[j][i] * Mf[(NJ + b) * NQ + NJ + j] * vq[NJ + b];
                sc[i * NS + k] = lamc[i] * (creal(eta) * creal(eta) + cimag(eta) * cimag(eta)) / den;
            }}
        }}
    }}
    return 0;
}}

int fm_modes(const double* plant, long stride, const double* Q, const double* Rinv,
             double* poles, double* score, double* rho, int* status, long npts, int nthreads) {{
    long k;
#ifdef _OPENMP
    if (nthreads > 0) omp_set_num_threads(nthreads);
#pragma omp parallel for schedule(dynamic, 16)
#endif
    for (k = 0; k < npts; ++k)
        status[k] = fm_point(plant + k * stride, Q, Rinv, poles + k * 2 * NS,
                             score + k * NM * NS, rho + k * NM);
    return 0;
}}
"""


#: Flags of the pole kernel (scalar code, IEEE arithmetic, no FMA contraction).
MODES_CFLAGS = (*CFLAGS, "-fno-math-errno", "-fcx-limited-range")


@dataclass
class ModesKernel:
    """Compiled closed-loop LQR poles and mode scores from rows of (A, B, M, K).

    Per configuration: the Hamiltonian ``[[A, -B R^-1 B^T], [-Q, -A^T]]``
    balanced (powers of 2), reduced to Hessenberg form (Householder), its
    eigenvalues by Francis double-shift QR, the ``n`` with the smallest real
    parts (the closed-loop poles), the eigenvectors of those with
    ``Im >= 0`` by inverse iteration, the clamped modes (Cholesky and Jacobi)
    and the scores of :func:`flexmodel.control.mode_scores`.  OpenMP over the
    configurations.  ``status`` is nonzero where the general path must be used
    (QR did not converge, M not positive definite).
    """

    n: int
    nq: int
    nj: int
    m: int
    _lib: ctypes.CDLL

    def __call__(
        self, rows: np.ndarray, Q: np.ndarray, R: np.ndarray, threads: int = 0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(poles (N, n) complex, score (N, m, n), rho (N, m), status (N,)) for rows (N, k)."""
        rs = np.ascontiguousarray(rows, dtype=np.float64)
        N = rs.shape[0]
        qf = np.asfortranarray(Q, dtype=np.float64)
        rinv = np.asfortranarray(np.linalg.inv(np.asarray(R, dtype=np.float64)))
        poles = np.empty((N, self.n), dtype=np.complex128)
        score = np.empty((N, self.m, self.n))
        rho = np.empty((N, self.m))
        status = np.empty(N, dtype=np.intc)
        if N:
            dp = ctypes.POINTER(ctypes.c_double)
            self._lib.fm_modes(
                rs.ctypes.data_as(dp), ctypes.c_long(rs.shape[1]), qf.ctypes.data_as(dp),
                rinv.ctypes.data_as(dp), poles.ctypes.data_as(dp), score.ctypes.data_as(dp),
                rho.ctypes.data_as(dp), status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                ctypes.c_long(N), ctypes.c_int(threads),
            )  # fmt: skip
        return poles, score, rho, status


def modes_kernel(n: int, nq: int, nj: int, m: int) -> ModesKernel | None:
    """The compiled :class:`ModesKernel` for these sizes, or None (no working compiler)."""
    if compiler_available() is None or min(n, nq, nj, m) < 1 or n != 2 * nq + nj:
        return None
    src = _MODES_SOURCE.format(n=n, nq=nq, nj=nj, m=m)
    lib = build_library(src, f"modes_{n}_{nq}_{nj}_{m}", MODES_CFLAGS)
    if lib is None:
        return None
    return ModesKernel(n, nq, nj, m, lib)
