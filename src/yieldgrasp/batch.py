"""Many grasp force problems on one grasp: a compiled exact solver and a batched active-set Newton solver.

Both solve exactly the problem of :mod:`yieldgrasp.forces` (same cones, no polyhedral approximation) for a
fixed grasp and fixed limits, with only the task wrench changing. The conic data are affine in the wrench
(``b(w) = b_0 + D w``), so :class:`CompiledForceSolver` builds Clarabel's solver once and only updates ``b``.
:meth:`CompiledForceSolver.solve_batch` goes further: it finds the optimal active set once with Clarabel, then
solves the KKT equations of that active set for every wrench at once with a vectorized Newton method, and
accepts a solution only if it is primal feasible with non-negative multipliers (then the KKT conditions hold
and, the problem being convex, it is the global optimum). Wrenches whose active set differs are solved by
Clarabel, and their active sets seed further Newton rounds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import clarabel
import numpy as np
import scipy.sparse as sp

from yieldgrasp.forces import ConicForm, ContactLimits, _clarabel_settings, build_force_problem, conic_form
from yieldgrasp.grasp import GraspAnalysis

FEAS_TOL = 1e-9
KKT_TOL = 1e-9


@dataclass(frozen=True)
class BatchSolution:
    """Optimal contact forces for a batch of wrenches.

    Attributes:
        forces: Stacked contact forces (N), shape (N, 3 n); NaN where infeasible.
        free_vectors: v* per wrench, shape (N, e).
        feasible: Whether each problem is feasible, shape (N,).
        method: ``newton`` or ``clarabel`` per wrench, shape (N,).
        kkt_residual: Largest KKT residual per wrench (stationarity, primal feasibility), shape (N,).
        wall_s: Wall time of the batch (s).
        clarabel_solves: How many wrenches needed Clarabel.
    """

    forces: np.ndarray
    free_vectors: np.ndarray
    feasible: np.ndarray
    method: np.ndarray
    kkt_residual: np.ndarray
    wall_s: float
    clarabel_solves: int

    @property
    def norms(self) -> np.ndarray:
        """||f|| per wrench (N), shape (N,)."""
        return np.linalg.norm(self.forces, axis=1)


class CompiledForceSolver:
    """Exact grasp force optimization for one grasp and one set of limits, for any number of wrenches.

    Args:
        grasp: Stage-2 analysis.
        limits: Contact constraints.
        subspace: ``active`` (B) or ``internal`` (A).
    """

    def __init__(self, grasp: GraspAnalysis, limits: ContactLimits, subspace: str = "active"):
        self.grasp = grasp
        self.limits = limits
        base = build_force_problem(grasp, np.zeros(6), limits, subspace)
        self.problem0 = base
        self.form: ConicForm = conic_form(base)
        cols = []
        for k in range(6):
            e = np.zeros(6)
            e[k] = 1.0
            cols.append(conic_form(base, particular=grasp.particular_force(e)).b - self.form.b)
        self.D = np.column_stack(cols)  # b(w) = b0 + D w
        self.F0 = -grasp.G_pinv  # particular force per unit wrench
        self.basis = base.basis
        self._P = sp.triu(sp.csc_matrix(self.form.P)).tocsc()
        self._A = sp.csc_matrix(self.form.A)
        self._solver = clarabel.DefaultSolver(
            self._P, self.form.q, self._A, self.form.b, self.form.cones, _clarabel_settings()
        )
        # Unpack the cone blocks for the Newton solver: (kind, first row, rows).
        self._blocks = [(kind, r0, nr) for kind, _i, r0, nr in self.form.blocks]

    def b(self, wrench: np.ndarray) -> np.ndarray:
        """Conic right-hand side for a wrench, shape (m,)."""
        return self.form.b + self.D @ np.asarray(wrench, dtype=float)

    def solve(self, wrench: np.ndarray):
        """One exact solve (Clarabel, data update only).

        Returns:
            (forces (3 n,), free vector (e,), status string, dual z (m,)).
        """
        w = np.asarray(wrench, dtype=float)
        self._solver.update(b=self.b(w))
        res = self._solver.solve()
        x = np.asarray(res.x)
        f = self.F0 @ w + self.basis @ x
        return f, x, str(res.status), np.asarray(res.z)

    # --- batched active-set Newton --------------------------------------------------------------------

    def _active_set(self, x: np.ndarray, z: np.ndarray, b: np.ndarray) -> tuple[int, ...]:
        s = b - self.form.A @ x
        active = []
        for j, (kind, r0, nr) in enumerate(self._blocks):
            if kind == "min_normal":
                if z[r0] > 1e-9 and abs(s[r0]) < 1e-6:
                    active.append(j)
            else:
                gap = s[r0] - np.linalg.norm(s[r0 + 1 : r0 + nr])
                if z[r0] > 1e-9 and abs(gap) < 1e-6 and np.linalg.norm(s[r0 + 1 : r0 + nr]) > 1e-6:
                    active.append(j)
        return tuple(active)

    def _constraints(self, X: np.ndarray, Bw: np.ndarray):
        """g_j(x) <= 0 for every block, batched: values (N, J), gradients (N, J, e) and Hessians (N, J, e, e)."""
        A = self.form.A
        N, e = X.shape
        J = len(self._blocks)
        g = np.empty((N, J))
        grad = np.empty((N, J, e))
        hess = np.zeros((N, J, e, e))
        S = Bw - X @ A.T  # slacks s = b - A x, (N, m)
        for j, (kind, r0, nr) in enumerate(self._blocks):
            if kind == "min_normal":
                g[:, j] = -S[:, r0]
                grad[:, j] = A[r0]
                continue
            sr = S[:, r0 + 1 : r0 + nr]
            nrm = np.linalg.norm(sr, axis=1)
            safe = np.maximum(nrm, 1e-300)
            u = sr / safe[:, None]
            Ar = A[r0 + 1 : r0 + nr]
            g[:, j] = nrm - S[:, r0]
            grad[:, j] = -u @ Ar + A[r0]
            # Hessian of ||b_r - A_r x||: A_r^T (I - u u^T) A_r / ||.||
            proj = np.eye(nr - 1)[None] - u[:, :, None] * u[:, None, :]
            hess[:, j] = np.einsum("ki,nkl,lj->nij", Ar, proj, Ar) / safe[:, None, None]
        return g, grad, hess

    def _newton(self, active: tuple[int, ...], Bw: np.ndarray, x0: np.ndarray, lam0: np.ndarray, iters: int = 12):
        P, q = self.form.P, self.form.q
        N = Bw.shape[0]
        e = P.shape[0]
        k = len(active)
        X = np.repeat(x0[None], N, axis=0)
        L = np.repeat(lam0[None], N, axis=0)
        idx = list(active)
        for _ in range(iters):
            g, grad, hess = self._constraints(X, Bw)
            ga, Ga, Ha = g[:, idx], grad[:, idx], hess[:, idx]
            r1 = X @ P.T + q[None] + np.einsum("nj,nje->ne", L, Ga)
            r2 = ga
            KKT = np.zeros((N, e + k, e + k))
            KKT[:, :e, :e] = P[None] + np.einsum("nj,njab->nab", L, Ha)
            KKT[:, :e, e:] = np.transpose(Ga, (0, 2, 1))
            KKT[:, e:, :e] = Ga
            rhs = -np.concatenate([r1, r2], axis=1)
            try:
                step = np.linalg.solve(KKT, rhs[..., None])[..., 0]
            except np.linalg.LinAlgError:
                step = np.zeros_like(rhs)
                for n in range(N):
                    step[n] = np.linalg.lstsq(KKT[n], rhs[n], rcond=None)[0]
            X = X + step[:, :e]
            L = L + step[:, e:]
            if np.max(np.abs(step)) < 1e-13:
                break
        g, grad, _ = self._constraints(X, Bw)
        r1 = X @ P.T + q[None] + np.einsum("nj,nje->ne", L, grad[:, idx])
        stat = np.max(np.abs(r1), axis=1)
        feas = np.max(np.maximum(g, 0.0), axis=1)
        comp = np.max(np.abs(g[:, idx]), axis=1) if k else np.zeros(N)
        ok = (stat < KKT_TOL * (1 + np.abs(X).max(axis=1))) & (feas < FEAS_TOL * 100) & (comp < FEAS_TOL * 100)
        if k:
            ok &= np.all(L >= -1e-12, axis=1)
        return X, ok, np.maximum.reduce([stat, feas, comp])

    def solve_batch(self, wrenches: np.ndarray, max_rounds: int = 4) -> BatchSolution:
        """Exact optimal forces for every wrench of a batch (N, 6).

        Returns:
            The batch solution.
        """
        t0 = time.perf_counter()
        W = np.atleast_2d(np.asarray(wrenches, dtype=float))
        N = W.shape[0]
        e = self.basis.shape[1]
        Bw = self.form.b[None] + W @ self.D.T
        X = np.full((N, e), np.nan)
        done = np.zeros(N, dtype=bool)
        feasible = np.ones(N, dtype=bool)
        method = np.array(["newton"] * N, dtype=object)
        resid = np.full(N, np.nan)
        n_clarabel = 0
        todo = np.arange(N)
        for _ in range(max_rounds):
            if todo.size == 0:
                break
            # Seed from the wrench nearest the batch's centre among those left.
            seed = todo[np.argmin(np.linalg.norm(W[todo] - W[todo].mean(axis=0), axis=1))]
            f, x, status, z = self.solve(W[seed])
            n_clarabel += 1
            if status not in ("Solved", "AlmostSolved"):
                feasible[seed], done[seed], method[seed] = False, True, "clarabel"
                todo = todo[todo != seed]
                continue
            active = self._active_set(x, z, Bw[seed])
            lam0 = np.array([z[self._blocks[j][1]] for j in active])
            Xn, ok, res = self._newton(active, Bw[todo], x, lam0)
            X[todo[ok]] = Xn[ok]
            resid[todo[ok]] = res[ok]
            done[todo[ok]] = True
            if not ok[np.flatnonzero(todo == seed)[0]]:  # the seed itself at least: trust Clarabel
                X[seed], done[seed], method[seed], resid[seed] = x, True, "clarabel", 0.0
            todo = np.flatnonzero(~done)
        for i in todo:  # whatever is left: one exact solve each
            f, x, status, _ = self.solve(W[i])
            n_clarabel += 1
            method[i] = "clarabel"
            if status in ("Solved", "AlmostSolved"):
                X[i], resid[i] = x, 0.0
            else:
                feasible[i] = False
        forces = W @ self.F0.T + np.where(np.isnan(X), 0.0, X) @ self.basis.T
        forces[~feasible] = np.nan
        return BatchSolution(
            forces=forces,
            free_vectors=X,
            feasible=feasible,
            method=method,
            kkt_residual=resid,
            wall_s=time.perf_counter() - t0,
            clarabel_solves=n_clarabel,
        )
