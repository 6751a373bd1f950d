"""The adaptive Radau IIA of :class:`~.radau.AdaptiveRadau` with its loop compiled: ``radau5-adaptive`` with jit.

:class:`CompiledRadau` takes the same CasADi ODE and Jacobian and makes the same decisions as
:class:`~.radau.AdaptiveRadau` (the readable reference, and the test oracle: both take the same steps), but the
per-step work runs in C (``radau5_kernel.c``): the three stage right-hand sides (CasADi-generated C), the
transformed residual, the real and complex triangular solves, the error estimate, the step-size controller and
the dense output. Python does what is rare: the Jacobian (CasADi's virtual machine, one call per refresh) and,
once per sparsity pattern, the symbolic factorisation.

The linear algebra: LU without pivoting of ``s I - J`` (``Re s > 0``) in a symmetric fill-reducing order
(SuperLU's minimum degree on ``J + J^T``), on the filled pattern, as operation lists computed here once. In that
order the solves agree with pivoted SuperLU to 1e-11 or better for h from 1e-5 to 2 s at 5 and 40 elements per
chain; an inexact solve would only slow simplified Newton (the matrix is its preconditioner), never move the
converged stages.

Compiled libraries are kept in :func:`compiled_root` (``$ARECIBO_JIT_DIR/compiled`` or
``~/.cache/arecibo_casadi/jit/compiled``), named by a hash of the generated C and the compiler flags, so a
library is built once per right-hand side and shared by processes and later runs; it is compiled in a temporary
folder and renamed into place, so no process ever loads half a file. Nothing is written to the current folder.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import heapq
import math
import os
from pathlib import Path

import casadi as ca
import numpy as np

from arecibo_casadi.infra.jit import compile_shared, compiled_root, compiler
from arecibo_casadi.simulate import radau

#: the compiler flags: the generated right-hand side at -O1 (at 40 elements -O2 took 26 s to compile against
#: 3.5 s, for 0.31 s against 0.33 s per 70 s run), its helpers hidden so that they are called directly, not through
#: the library's symbol table (0.29 s -> 0.23 s per run at 40 elements); the kernel's loops at -O2 with complex
#: products and quotients inlined without C99's inf/nan recovery (a non-finite Newton increment rejects the step)
RHS_FLAGS = ("-O1", "-fvisibility=hidden")
KERNEL_FLAGS = ("-O2", "-fcx-limited-range")
RHS_NAME = "arecibo_rhs"

_KERNEL_C = Path(__file__).with_name("radau5_kernel.c")

# indices into the kernel's integer and real state arrays (the enums of radau5_kernel.c, same order)
_I_FIELDS = (
    "n nnzj nnzf nout k have_j jac_fresh have_lu have_z first rejected steps max_steps max_newton "
    "c_steps c_accepted c_rejected c_rhs c_lu c_newton c_newton_fail"
).split()
_R_FIELDS = (
    "t h lu_h t_end rtol atol hmax jac_rate newton_tol h_old err gamma alpha beta quot1 quot2 kink_t0 kink_dt"
).split()
I = {name: i for i, name in enumerate(_I_FIELDS)}
R = {name: i for i, name in enumerate(_R_FIELDS)}
_RUN_CODES = {
    2: "more than max_steps steps",
    3: "step size underflow after Newton failures",
    4: "step size underflow (error test)",
    5: "the right-hand side failed",
}


# --------------------------------------------------------------------------- symbolic factorisation


@functools.lru_cache(maxsize=16)
def _symbolic_cached(n: int, rows: tuple, cols: tuple) -> dict:
    """:func:`symbolic_lu`, kept on disk beside the kernels: the ordering needs scipy's SuperLU, whose import
    (0.4-0.6 s) would otherwise be most of a short run's start-up. Keyed by the pattern, this module's source and
    scipy's version, so a stored ordering is never handed to other code."""
    import scipy

    key = hashlib.sha256(repr((n, rows, cols, scipy.__version__)).encode() + Path(__file__).read_bytes()).hexdigest()[
        :24
    ]
    path = compiled_root() / f"lu-{key}.npz"
    if path.is_file():
        try:
            with np.load(path) as stored:
                return {name: stored[name] for name in stored.files}
        except (OSError, ValueError, EOFError):
            pass  # a damaged file: computed again and rewritten
    out = symbolic_lu(n, np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.stem}-{os.getpid()}.tmp.npz")
        np.savez(tmp, **out)
        os.replace(tmp, path)  # atomic: a reader sees a whole file or none
    except OSError:
        pass  # a read-only cache: computed in every process
    return out


def symbolic_lu(n: int, rows: np.ndarray, cols: np.ndarray) -> dict:
    """The operation lists of LU without pivoting of ``s I - J`` for J with nonzeros at (rows, cols).

    Returns int64 arrays: ``perm`` (row i of the ordered system is state perm[i]), the filled pattern in CSR
    (``rowptr``, ``col``, ``diag``), ``jmap`` (position of each Jacobian nonzero in the filled pattern) and
    the row-by-row (IKJ) elimination: row i's eliminations are ``elim_row[i]:elim_row[i + 1]``; for each
    eliminated (i, k), ``elim_ik``, ``elim_kk`` and the update
    pairs ``upd_dst[u] -= l * upd_src[u]`` for u in ``elim_start[e]:elim_start[e + 1]``.
    """
    import scipy.sparse
    import scipy.sparse.linalg

    pattern = scipy.sparse.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsc()
    pattern = pattern + scipy.sparse.identity(n, format="csc")
    # the order: SuperLU's minimum degree on J + J^T with diagonal pivots (the same row and column order)
    lu = scipy.sparse.linalg.splu(
        (pattern + 4.0 * n * scipy.sparse.identity(n)).tocsc(),
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )
    # SuperLU factors Pr A Pc with A's column i moved to position perm_c[i] (scipy's SuperLU documentation)
    position = np.asarray(lu.perm_c, dtype=np.int64)  # position[state] = its index in the ordered system
    order = np.empty(n, dtype=np.int64)
    order[position] = np.arange(n)  # order[i] = the state at ordered position i
    pr = pattern.tocoo()
    ordered_rows = [set() for _ in range(n)]
    for r_, c_ in zip(position[pr.row], position[pr.col], strict=True):
        ordered_rows[int(r_)].add(int(c_))
    # symbolic elimination row by row: row i gains the upper part of every row k < i it eliminates
    upper = [None] * n
    filled = []
    for i in range(n):
        row = set(ordered_rows[i])
        heap = [c for c in row if c < i]
        heapq.heapify(heap)
        done = set()
        while heap:
            k = heapq.heappop(heap)
            if k in done:
                continue
            done.add(k)
            for j in upper[k]:
                if j not in row:
                    row.add(j)
                    if j < i:
                        heapq.heappush(heap, j)
        cols_i = sorted(row)
        filled.append(cols_i)
        upper[i] = [j for j in cols_i if j > i]
    rowptr = np.zeros(n + 1, dtype=np.int64)
    rowptr[1:] = np.cumsum([len(c) for c in filled])
    col = np.concatenate([np.asarray(c, dtype=np.int64) for c in filled])
    where = [{c: rowptr[i] + q for q, c in enumerate(filled[i])} for i in range(n)]
    diag = np.array([where[i][i] for i in range(n)], dtype=np.int64)
    jmap = np.array([where[int(position[r_])][int(position[c_])] for r_, c_ in zip(rows, cols, strict=True)])
    elim_row, elim_ik, elim_kk, elim_start, upd_dst, upd_src = [0], [], [], [0], [], []
    for i in range(n):
        for q, k in enumerate(filled[i]):
            if k >= i:
                break
            elim_ik.append(rowptr[i] + q)
            elim_kk.append(diag[k])
            for j in upper[k]:
                upd_dst.append(where[i][j])
                upd_src.append(where[k][j])
            elim_start.append(len(upd_dst))
        elim_row.append(len(elim_ik))
    as64 = functools.partial(np.asarray, dtype=np.int64)
    return {
        "perm": as64(order),
        "rowptr": rowptr,
        "col": col,
        "diag": diag,
        "jmap": as64(jmap),
        "elim_row": as64(elim_row),
        "elim_ik": as64(elim_ik),
        "elim_kk": as64(elim_kk),
        "elim_start": as64(elim_start),
        "upd_dst": as64(upd_dst),
        "upd_src": as64(upd_src),
    }


_PATTERN_KEYS = (
    "perm",
    "rowptr",
    "col",
    "diag",
    "jmap",
    "elim_row",
    "elim_ik",
    "elim_kk",
    "elim_start",
    "upd_dst",
    "upd_src",
)


# --------------------------------------------------------------------------- compilation and its cache


def _renamed(ode: ca.Function) -> ca.Function:
    """``ode`` as one Function named RHS_NAME (SX inlined when it is SX), for code generation."""
    if ode.is_a("SXFunction"):
        args = ode.sx_in()
    else:
        args = ode.mx_in()
    return ca.Function(RHS_NAME, args, ode.call(args))


def _generated_c(f: ca.Function) -> str:
    cg = ca.CodeGenerator(
        f"{RHS_NAME}.c", {"with_header": False, "casadi_real": "double", "casadi_int": "long long int"}
    )
    cg.add(f)
    return cg.dump()


_PRELUDE = f"""typedef double casadi_real;
typedef long long int casadi_int;
int {RHS_NAME}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
#define RHS_NAME {RHS_NAME}
"""


def _compile(rhs_c: str, kernel_c: str, target: Path) -> float:
    """Compile the two translation units into ``target`` (atomically); returns the seconds it took."""
    return compile_shared(
        {"rhs.c": rhs_c, "kernel.c": kernel_c},
        [
            ["{cc}", *RHS_FLAGS, "-fPIC", "-c", "rhs.c", "-o", "rhs.o"],
            ["{cc}", *KERNEL_FLAGS, "-std=c99", "-fPIC", "-c", "kernel.c", "-o", "kernel.o"],
            ["{cc}", "-shared", "kernel.o", "rhs.o", "-o", "lib.so", "-lm"],
        ],
        target,
        "the radau5 kernel",
    )


class Kernel:
    """A loaded kernel for one right-hand side: the library, the generated Function's work sizes."""

    def __init__(self, ode: ca.Function):
        f = _renamed(ode)
        rhs_c = _generated_c(f)
        kernel_c = _PRELUDE + _KERNEL_C.read_text()
        key = hashlib.sha256(
            "\0".join([rhs_c, kernel_c, " ".join(RHS_FLAGS), " ".join(KERNEL_FLAGS), ca.__version__]).encode()
        ).hexdigest()[:24]
        self.path = compiled_root() / f"radau5-{key}.so"
        self.compile_s = 0.0
        self.cached = self.path.exists()
        if not self.cached:
            self.compile_s = _compile(rhs_c, kernel_c, self.path)
        self.lib = ctypes.CDLL(str(self.path))
        self.lib.radau5_run.restype = ctypes.c_int
        self.lib.radau5_run.argtypes = [ctypes.c_void_p] * 17
        self.lib.radau5_set_constants.argtypes = [ctypes.c_void_p] * 5
        self.lib.radau5_work_size.restype = ctypes.c_longlong
        self.lib.radau5_work_size.argtypes = [ctypes.c_longlong]
        self.sizes = (f.sz_arg(), f.sz_res(), f.sz_iw(), f.sz_w())
        self.n_in = f.nnz_in(0)
        self._constants = {
            "c": np.ascontiguousarray(radau.C),
            "a_inv": np.ascontiguousarray(radau.A_INV),
            "t": np.ascontiguousarray(_real_t(radau.T)),
            "t_inv": np.ascontiguousarray(np.vstack([radau.T_INV[0].real, radau.T_INV[1].real, radau.T_INV[1].imag])),
            "dd": np.ascontiguousarray(radau.DD),
        }
        self.lib.radau5_set_constants(*(a.ctypes.data for a in self._constants.values()))


def _real_t(T: np.ndarray) -> np.ndarray:
    """dZ_s = TM[s] . (dw0, Re dw1, Im dw1) for dZ = Re(T @ [dw0, dw1, conj(dw1)]) with dw0 real."""
    return np.column_stack([T[:, 0].real, (T[:, 1] + T[:, 2]).real, (-T[:, 1].imag + T[:, 2].imag)])


@functools.lru_cache(maxsize=16)
def _kernel_cached(ode: ca.Function) -> Kernel:
    return Kernel(ode)


def kernel_for(ode: ca.Function) -> Kernel:
    """The compiled kernel of ``ode``, built (or loaded from the on-disk cache) once per process."""
    return _kernel_cached(ode)


# --------------------------------------------------------------------------- the solver


class CompiledRadau:
    """:class:`~.radau.AdaptiveRadau` with its loop in C: the same arguments, ``integrate``, ``stats`` and ``h``."""

    MAX_NEWTON = radau.AdaptiveRadau.MAX_NEWTON

    def __init__(
        self,
        ode: ca.Function,
        jac: ca.Function,
        p,
        *,
        rtol: float = 1e-6,
        atol: float = 1e-8,
        h0: float | None = None,
        max_steps: int = 1_000_000,
        h_max: float = math.inf,
        jac_rate: float = 1e-3,
        keep_step: tuple[float, float] = radau.AdaptiveRadau.KEEP_STEP,
    ):
        self.ode, self.jac = ode, jac
        self.kernel = kernel_for(ode)
        n = ode.nnz_in(0)
        self.n = n
        sp = jac.sparsity_out(0)
        rows, cols = sp.get_triplet()
        self.pattern = _symbolic_cached(n, tuple(rows), tuple(cols))
        self._pattern_ptrs = (ctypes.c_void_p * len(_PATTERN_KEYS))(
            *(self.pattern[k].ctypes.data for k in _PATTERN_KEYS)
        )
        nnzf = len(self.pattern["col"])
        self.ist = np.zeros(len(_I_FIELDS), dtype=np.int64)
        self.rst = np.zeros(len(_R_FIELDS), dtype=float)
        self.ist[I["n"]], self.ist[I["nnzj"]], self.ist[I["nnzf"]] = n, len(rows), nnzf
        self.ist[I["max_steps"]], self.ist[I["max_newton"]] = max_steps, self.MAX_NEWTON
        self.rtol, self.atol = float(rtol), float(atol)
        self.rst[R["rtol"]], self.rst[R["atol"]] = self.rtol, self.atol
        self.rst[R["hmax"]], self.rst[R["jac_rate"]] = h_max, jac_rate
        self.rst[R["quot1"]], self.rst[R["quot2"]] = keep_step
        self.newton_tol = max(10 * np.finfo(float).eps / self.rtol, min(0.03, self.rtol**0.5))
        self.rst[R["newton_tol"]] = self.newton_tol
        self.rst[R["gamma"]] = radau.GAMMA
        self.rst[R["alpha"]], self.rst[R["beta"]] = radau.ALPHA_BETA.real, radau.ALPHA_BETA.imag
        self.h = h0
        self.h_max = h_max
        self.max_steps = max_steps
        self.jac_nz = np.zeros(len(rows))
        self.lu_r = np.zeros(nnzf)
        self.lu_c = np.zeros(2 * nnzf)
        self.Z_last = np.zeros(3 * n)
        self.f0 = np.zeros(n)
        self.work = np.zeros(self.kernel.lib.radau5_work_size(n))
        sz_arg, sz_res, sz_iw, sz_w = self.kernel.sizes
        self._iw = np.zeros(max(sz_iw, 1), dtype=np.int64)
        self._w = np.zeros(max(sz_w, 1))
        self._arg = (ctypes.c_void_p * max(sz_arg, 3))()
        self._res = (ctypes.c_void_p * max(sz_res, 1))()
        self.n_jac = 0
        #: (first, spacing) s of the right-hand side's kinks in the integration's time, or None (radau.to_kink)
        self.kinks = None
        self.set_parameters(p)

    @property
    def compile_s(self) -> float:
        return self.kernel.compile_s

    def set_parameters(self, p) -> None:
        self.p = np.ascontiguousarray(np.asarray(p, dtype=float).ravel())
        self._p_dm = ca.DM(self.p)  # the Jacobian is kept, as in AdaptiveRadau.set_parameters

    @property
    def stats(self) -> dict:
        ist = self.ist
        return {
            "n_steps": int(ist[I["c_steps"]]),
            "n_accepted": int(ist[I["c_accepted"]]),
            "n_rejected": int(ist[I["c_rejected"]]),
            "n_rhs": int(ist[I["c_rhs"]]),
            "n_jac": self.n_jac,
            "n_lu": int(ist[I["c_lu"]]),
            "n_newton": int(ist[I["c_newton"]]),
            "n_newton_failures": int(ist[I["c_newton_fail"]]),
        }

    def _jacobian(self, x: np.ndarray, t: float) -> None:
        self.n_jac += 1
        j = self.jac(x, t, self._p_dm)
        nz = np.asarray(j.nonzeros()) if isinstance(j, ca.DM) else np.asarray(j).ravel(order="F")
        self.jac_nz[:] = nz
        self.ist[I["have_j"]], self.ist[I["jac_fresh"]], self.ist[I["have_lu"]] = 1, 1, 0

    def integrate(self, x0, t0: float, t_out) -> np.ndarray:
        """The states at the times ``t_out`` (ascending, > t0), columns; raises RuntimeError on failure."""
        x = np.array(x0, dtype=float).ravel()
        t_out = np.ascontiguousarray(t_out, dtype=float)
        t_end = float(t_out[-1])
        out = np.zeros((t_out.size, self.n))  # row k is output k (the kernel writes contiguous columns)
        if self.h is None:
            self.h = min(1e-3 * max(t_end - t0, 1e-6), self.h_max)
        ist, rst = self.ist, self.rst
        rst[R["kink_t0"]], rst[R["kink_dt"]] = self.kinks if self.kinks is not None else (0.0, 0.0)
        h = radau.to_kink(float(t0), min(self.h, t_end - t0, self.h_max), self.kinks)
        rst[R["t"]], rst[R["h"]], rst[R["t_end"]] = float(t0), h, t_end
        ist[I["nout"]], ist[I["k"]], ist[I["steps"]] = t_out.size, 0, 0
        ist[I["first"]], ist[I["rejected"]] = 1, 0
        self.f0[:] = np.asarray(self.ode(x, float(t0), self._p_dm)).ravel()
        ist[I["c_rhs"]] += 1
        while True:
            code = self.kernel.lib.radau5_run(
                ist.ctypes.data,
                rst.ctypes.data,
                ctypes.addressof(self._pattern_ptrs),
                self.p.ctypes.data,
                self.jac_nz.ctypes.data,
                x.ctypes.data,
                self.Z_last.ctypes.data,
                self.f0.ctypes.data,
                self.lu_r.ctypes.data,
                self.lu_c.ctypes.data,
                t_out.ctypes.data,
                out.ctypes.data,
                self.work.ctypes.data,
                self._iw.ctypes.data,
                self._w.ctypes.data,
                ctypes.addressof(self._arg),
                ctypes.addressof(self._res),
            )
            if code == 1:
                self._jacobian(x, float(rst[R["t"]]))
                continue
            if code != 0:
                raise RuntimeError(
                    f"radau5-adaptive (compiled): {_RUN_CODES.get(code, f'code {code}')} at t = {rst[R['t']]:g}"
                )
            break
        self.h = max(float(rst[R["h"]]), 1e-12)
        return out.T.copy()


__all__ = ["CompiledRadau", "Kernel", "compiled_root", "compiler", "kernel_for", "symbolic_lu"]
