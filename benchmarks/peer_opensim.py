"""OpenSim 4.6 as a peer: the Fig. 3c lever with two muscles, integrated by OpenSim's Manager.

The model is the project's own export (``antagonist.interop.opensim.to_osim`` of the
bundled ``fig3-high`` scenario): the lever and its 3 kg tip mass on a ``PinJoint``, two
``DeGrooteFregly2016Muscle`` with rigid tendons wrapped over a ``WrapCylinder`` pulley
(moment arm exactly r), the stops as a ``CoordinateLimitForce``. What the export leaves
out is added here:

* the activations: a ``PrescribedController`` with ``Constant`` controls a1 = 1 and a2
  from eq. (11), as in Fig. 3c (the export ignores activation dynamics: activation =
  control);
* the load torque τ_L (tip force F_L l, plus the 20 Nm pulse over [2, 2.02) s): a
  ``CoordinateActuator`` on ``alpha`` whose actuation is overridden to −τ_L. The run is
  integrated in three pieces, [0, 2], [2, 2.02] and [2.02, 5] s, with the override set
  between them, so the pulse edges fall on step boundaries as in antagonist's engine.

The muscles are OpenSim's, not ours (DeGroote-Fregly curves; far less force-velocity
viscosity: see ``interop/opensim.py``), so α differs from ours by a lot, by
construction, as MuJoCo's does. :func:`opensim_lever` also reports OpenSim's own
integration error at the chosen step, against its error-controlled Runge-Kutta-Merson
at accuracy 1e-10 on the same model, so the two kinds of difference can be told apart.

Needs ``pip install opensim`` (wheels for CPython 3.11-3.13 on Linux x86-64); without it
:class:`OpenSimLever` raises :class:`ImportError` with that command.
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np

import antagonist as ag

__all__ = ["OpenSimLever"]

_METHODS = ("RungeKuttaMerson", "RungeKutta3", "RungeKutta2", "ExplicitEuler", "RungeKuttaFeldberg")


def _opensim():
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", r"builtin type [Ss]wig\w* has no __module__", DeprecationWarning)
            import opensim
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("OpenSim is not installed: pip install opensim") from exc
    opensim.Logger.removeFileSink()  # else it writes opensim.log into the working folder
    opensim.Logger.setLevelString("warn")
    return opensim


class OpenSimLever:
    """The ``fig3-high`` workload as an OpenSim model, built once; :meth:`run` is what is timed."""

    def __init__(self):
        from antagonist.interop.opensim import to_osim
        from antagonist.scenario.resolve import resolve_scenario

        osim = self.osim = _opensim()
        scenario = resolve_scenario(ag.load_scenario(ag.bundled_scenario("fig3-high")))
        self.a1, self.a2 = float(scenario.activation.a1[0]), float(scenario.activation.a2[0])
        with tempfile.TemporaryDirectory() as tmp:
            model = osim.Model(str(to_osim(scenario, Path(tmp) / "fig3-high.osim")))
        load = osim.CoordinateActuator("alpha")
        load.setName("load_torque")
        load.setOptimalForce(1.0)  # actuation [Nm] = override value
        model.addForce(load)
        controller = osim.PrescribedController()
        controller.setName("constant_activations")
        for name in ("extensor", "flexor"):
            controller.addActuator(model.getMuscles().get(name))
        model.addController(controller)
        controller.prescribeControlForActuator("extensor", osim.Constant(self.a1))
        controller.prescribeControlForActuator("flexor", osim.Constant(self.a2))
        self.model, self.load = model, load
        self.initial = model.initSystem()
        self.load.overrideActuation(self.initial, True)
        # τ_L of the scenario's loads (positive pushes the lever down), per piece of the run.
        tip = -15.0 * scenario.plant.joint.length  # F_L l [Nm]
        self.pieces = ((2.0, tip), (2.02, tip + 20.0), (5.0, tip))
        self.version = osim.GetVersion() if hasattr(osim, "GetVersion") else "4"
        self._reference = None

    def _manager(self, method, dt, accuracy):
        osim = self.osim
        manager = osim.Manager(self.model)
        manager.setIntegratorMethod(getattr(osim.Manager, f"IntegratorMethod_{method}"))
        if accuracy is None:
            manager.setIntegratorFixedStepSize(dt)
        else:
            manager.setIntegratorAccuracy(accuracy)
            manager.setIntegratorMaximumStepSize(dt)
        return manager

    def run(self, dt=1e-3, method="RungeKuttaMerson", accuracy=None):
        """Integrate 5 s; returns ``{"time", "alpha", "steps", "note"}`` (α at every integrator step).

        Parameters
        ----------
        dt : float
            Fixed step [s] (``setIntegratorFixedStepSize``), or with ``accuracy`` the
            largest step.
        method : str
            One of OpenSim's Manager integrators (Simbody's): "RungeKuttaMerson" (4th
            order, 5 stages), "RungeKutta3", "RungeKutta2", "ExplicitEuler", ...
        accuracy : float or None
            None: fixed steps of ``dt``. A number: error-controlled steps at this accuracy.
        """
        if method not in _METHODS:
            raise ValueError(f"method must be one of {', '.join(_METHODS)}, got {method!r}")
        osim = self.osim
        state = osim.State(self.initial)
        state.setTime(0.0)
        times, alphas = [], []
        for t_end, tau_load in self.pieces:
            self.load.setOverrideActuation(state, -tau_load)  # generalised force = −τ_L
            manager = self._manager(method, dt, accuracy)
            manager.initialize(state)
            state = osim.State(manager.integrate(t_end))
            table = manager.getStatesTable()
            first = 1 if times else 0  # a piece's first row is the previous piece's last
            times.append(np.asarray(table.getIndependentColumn())[first:])
            alphas.append(table.getDependentColumn("/jointset/hinge/alpha/value").to_numpy()[first:])
        time, alpha = np.concatenate(times), np.concatenate(alphas)
        how = f"fixed step {dt:g} s" if accuracy is None else f"accuracy {accuracy:g}, max step {dt:g} s"
        note = (
            f"OpenSim {self.version} Manager {method}, {how}; DeGrooteFregly2016 muscles (rigid tendon) "
            "over a WrapCylinder, from antagonist.interop.opensim.to_osim; constant controls; "
            "tau_L by an overridden CoordinateActuator, the run split at the pulse edges"
        )
        return {"time": time, "alpha": alpha, "steps": time.size - 1, "note": note}

    def on_grid(self, result, grid):
        """α of a :meth:`run` result at the times ``grid`` [s] (exact where the steps land on it)."""
        return np.interp(grid, result["time"], result["alpha"])

    def own_error(self, result):
        """max |α − α_OpenSim,ref| [rad] of a :meth:`run` result on its own steps, against
        error-controlled Runge-Kutta-Merson at accuracy 1e-10 (max step 0.1 ms; computed once)."""
        if self._reference is None:
            self._reference = self.run(1e-4, "RungeKuttaMerson", accuracy=1e-10)
        ref = self._reference
        return float(np.abs(result["alpha"] - np.interp(result["time"], ref["time"], ref["alpha"])).max())


def _main():
    import time

    lever = OpenSimLever()
    ours = ag.simulate(ag.load_scenario(ag.bundled_scenario("fig3-high")))
    for args in ((1e-3, "RungeKuttaMerson", None), (1e-3, "RungeKuttaMerson", 1e-6)):
        t0 = time.perf_counter()
        res = lever.run(*args)
        wall = time.perf_counter() - t0
        err = np.abs(lever.on_grid(res, ours.time) - ours.alpha).max()
        print(
            f"{args}: {wall * 1e3:.1f} ms, {res['steps']} steps, {wall / res['steps'] * 1e6:.1f} us/step; "
            f"max |alpha - ours| {err:.3e} rad; vs OpenSim's own accuracy-1e-10 run {lever.own_error(res):.2e} rad"
        )
        print(f"    {res['note']}")


if __name__ == "__main__":
    _main()
