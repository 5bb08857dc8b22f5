"""The delayed sampled closed loop as a linear discrete-time system (see :mod:`~antagonist.analysis.delay_stability`).

:class:`DelayedLoop` holds what does not depend on the delays (the equilibrium, the
plant's zero-order-hold discretisation Φ, Γ, the controller's slopes) and builds, for
delays d (whole samples per path) and a K_comp choice,

* :meth:`~DelayedLoop.matrix`: the one-sample map M of the full state, delay lines
  included as shift registers, whose eigenvalues :func:`numpy.linalg.eigvals` gives;
* :meth:`~DelayedLoop.characteristic`: det T(z), the same eigenvalues (z ≠ 0) as the roots
  of a small matrix function: with the shift registers eliminated (a signal delayed by d
  is z^(−d) times itself), only the plant's state, the controller's memory and the
  command remain, n + 6 unknowns whatever the delays;
* :meth:`~DelayedLoop.unstable_roots`: how many eigenvalues lie outside the unit circle,
  by the argument principle on det T along |z| = 1. det T(z) is a polynomial in z of
  degree q = n + 4 (leading coefficient 1) plus powers of 1/z, so the eigenvalues outside
  the circle number q − W, W the winding number of det T around 0. It costs a few
  thousand small determinants, where the dense eigenvalues of M cost O(size³) with
  size = n + 4 + 2 (samples held in the delay lines).
"""

from __future__ import annotations

import numpy as np

from antagonist.analysis.closed_loop import closed_loop_equilibrium, controller_jacobian, resting_scenario
from antagonist.analysis.dense import eigenvalues
from antagonist.analysis.linear_system import linearize_system
from antagonist.engine.prepare import prepare

__all__ = ["DENSE_SIZE", "DelayedLoop"]

_MEMORY = 4  # the controller's memory: PI integral, previous error, previous command (2)
#: Up to this many states, :meth:`DelayedLoop.unstable_roots` counts M's eigenvalues directly.
DENSE_SIZE = 120


class DelayedLoop:
    """The delay-independent parts of the delayed closed loop of ``scenario`` at rest (references at ``at``)."""

    def __init__(self, scenario, at=None):
        from scipy.linalg import expm  # imported here: only this analysis needs it

        resting = resting_scenario(scenario)
        self.spec = resting.activation
        self.at = scenario.duration if at is None else at
        self.eq = closed_loop_equilibrium(scenario, at=at)
        plan = prepare(resting)
        self.pc = plan.run.system.plant
        self.dynamic = "activation_dynamics" in plan.layout.slices
        n = len(plan.layout)
        x = np.zeros(n)
        x[0] = self.eq.alpha
        if self.dynamic:
            x[plan.layout.slices["activation_dynamics"]] = self.eq.u
        lin = linearize_system(resting, x=x, u=self.eq.u, side="mean")
        self.period = 1.0 / self.spec.options.sample_rate
        big = np.zeros((n + 2, n + 2))
        big[:n, :n], big[:n, n:] = lin.jacobian, lin.input_matrix
        zoh = expm(big * self.period)
        self.phi, self.gamma, self.n = zoh[:n, :n], zoh[:n, n:], n
        self._jacobians = {}

    def jacobian(self, measured: bool) -> np.ndarray:
        """The controller's slopes (:func:`~antagonist.analysis.closed_loop.controller_jacobian`)."""
        if measured not in self._jacobians:
            self._jacobians[measured] = controller_jacobian(self.spec, self.pc, self.eq, self.at, measured)[0]
        return self._jacobians[measured]

    def wiring(self, d: dict, source: str):
        """(source, measured, depth of the (α, ω) line, of the command line, of the activation line)."""
        ds, dk, de = d["spindle"], d["stiffness"], d["efferent"]
        if source == "delayed" and dk == 0:
            source = "muscles"
        measured = source == "delayed" or (source == "muscles" and (self.dynamic or de > 0))
        depth_u = de + (dk if source == "delayed" and not self.dynamic else 0)
        depth_a = dk if source == "delayed" and self.dynamic else 0
        return source, measured, max(ds, dk), depth_u, depth_a

    def matrix(self, d: dict, source: str) -> np.ndarray:
        """M: z_(k+1) = M z_k, z = (x | memory | (α, ω) line | command line | activation line)."""
        n, dynamic = self.n, self.dynamic
        ds, dk, de = d["spindle"], d["stiffness"], d["efferent"]
        source, measured, depth_y, depth_u, depth_a = self.wiring(d, source)
        at_c, at_y = n, n + _MEMORY
        at_u = at_y + 2 * depth_y
        at_a = at_u + 2 * depth_u
        size = at_a + 2 * depth_a

        def pick(start):  # rows selecting a pair of entries of z
            s = np.zeros((2, size))
            s[0, start], s[1, start + 1] = 1.0, 1.0
            return s

        x_pair = pick(0)  # (α, ω) now
        act_now = pick(n - 2) if dynamic else None

        def joint(delay):  # (α, ω) delay samples ago; line entry j holds sample k − j
            return x_pair if delay == 0 else pick(at_y + 2 * (delay - 1))

        if not measured:
            m = np.zeros((2, size))
        elif source == "delayed":
            m = pick(at_a + 2 * (dk - 1)) if dynamic else pick(at_u + 2 * (de + dk - 1))
        else:
            m = act_now if dynamic else pick(at_u + 2 * (de - 1))
        memory = np.zeros((_MEMORY, size))
        memory[:, at_c : at_c + _MEMORY] = np.eye(_MEMORY)
        update = self.jacobian(measured) @ np.vstack([joint(ds), joint(dk), m, memory])
        command = update[:2]
        held = command if de == 0 else pick(at_u + 2 * (de - 1))

        big = np.zeros((size, size))
        big[:n] = self.phi @ np.eye(n, size) + self.gamma @ held
        big[at_c : at_c + _MEMORY] = update[2:]
        for base, depth, newest in ((at_y, depth_y, x_pair), (at_u, depth_u, command), (at_a, depth_a, act_now)):
            if depth:
                big[base : base + 2] = newest
                for j in range(1, depth):
                    big[base + 2 * j : base + 2 * j + 2, base + 2 * (j - 1) : base + 2 * j] = np.eye(2)
        return big

    def characteristic(self, d: dict, source: str, z: np.ndarray) -> np.ndarray:
        """det T(z) at the points ``z`` (complex array): zero exactly at M's nonzero eigenvalues."""
        n, dynamic = self.n, self.dynamic
        ds, dk, de = d["spindle"], d["stiffness"], d["efferent"]
        source, measured, *_ = self.wiring(d, source)
        jac = self.jacobian(measured)
        z = np.asarray(z, dtype=complex).reshape(-1)
        w = 1.0 / z
        size = n + _MEMORY + 2
        c_x, c_u = slice(n, n + _MEMORY), slice(n + _MEMORY, size)
        t = np.zeros((z.size, size, size), dtype=complex)
        eye_n = np.eye(n)
        t[:, :n, :n] = z[:, None, None] * eye_n - self.phi
        t[:, :n, c_u] = -self.gamma[None] * (w**de)[:, None, None]
        joint = np.eye(2, n)  # (α, ω) of x
        acts = eye_n[n - 2 :] if dynamic else np.zeros((2, n))
        # m = mx(z) x + mu(z) u, the activations K_comp reads
        mx = np.zeros((z.size, 2, n), dtype=complex)
        mu = np.zeros(z.size, dtype=complex)
        if measured and dynamic:
            mx[:] = acts[None] * (w**dk if source == "delayed" else np.ones_like(w))[:, None, None]
        elif measured:
            mu = w ** (de + (dk if source == "delayed" else 0))
        for rows, out, diagonal in ((c_x, jac[2:], z), (c_u, jac[:2], None)):
            on_spindle, on_stiffness = out[:, 0:2] @ joint, out[:, 2:4] @ joint
            on_x = on_spindle[None] * (w**ds)[:, None, None] + on_stiffness[None] * (w**dk)[:, None, None]
            t[:, rows, :n] = -(on_x + np.einsum("ij,zjk->zik", out[:, 4:6], mx))
            memory = -out[:, 6:10][None].astype(complex).repeat(z.size, axis=0)
            if diagonal is not None:
                memory += diagonal[:, None, None] * np.eye(_MEMORY)
            t[:, rows, c_x] = memory
            command = -out[:, 4:6][None] * mu[:, None, None]
            if diagonal is None:
                command = command + np.eye(2)
            t[:, rows, c_u] = command
        return np.linalg.det(t)

    def unstable_roots(self, d: dict, source: str, *, max_refinements: int = 40) -> int:
        """Eigenvalues of M on or outside the unit circle (see the module docstring).

        Small systems (at most :data:`DENSE_SIZE` states) count M's eigenvalues; larger ones
        use the argument principle on det T(e^(iθ)). The modes of a loop sampled fast
        crowd near z = 1 (z = e^(sT) with |s| T << 1), so θ is sampled densely there
        (θ = π sinh(12 v) / sinh(12), v uniform in [−1, 1]), and every step over which the
        phase turns by more than 0.5 rad is halved until none does.
        """
        _, _, depth_y, depth_u, depth_a = self.wiring(d, source)
        size = self.n + _MEMORY + 2 * (depth_y + depth_u + depth_a)
        if size <= DENSE_SIZE:
            return int(np.sum(np.abs(eigenvalues(self.matrix(d, source))) >= 1.0))
        degree = (self.n + _MEMORY + 2) * (1 + max(depth_y, depth_u, depth_a))
        v = np.linspace(-1.0, 1.0, max(4001, 32 * degree + 1))
        theta = np.pi * np.sinh(12.0 * v) / np.sinh(12.0)
        f = self.characteristic(d, source, np.exp(1j * theta))
        for _ in range(max_refinements):
            if np.any(f == 0.0):
                return 1  # an eigenvalue on the circle: not asymptotically stable
            coarse = np.flatnonzero(np.abs(np.angle(f[1:] / f[:-1])) > 0.5)
            if not coarse.size:
                break
            mid = 0.5 * (theta[coarse] + theta[coarse + 1])
            theta = np.insert(theta, coarse + 1, mid)
            f = np.insert(f, coarse + 1, self.characteristic(d, source, np.exp(1j * mid)))
        winding = np.sum(np.angle(f[1:] / f[:-1])) / (2.0 * np.pi)
        return int(self.n + _MEMORY - round(winding))
