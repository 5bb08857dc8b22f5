"""The plant as an OpenSim 4 model (``.osim``): lever, pulley and two DeGroote-Fregly muscles.

:func:`to_osim` writes it with the ``opensim`` package (extra ``antagonist[opensim]``;
wheels for CPython 3.11-3.13); :func:`osim_mapping` computes the mapping without it. Ground:
x right, y up, rotations about +z.

* ``lever``: mass m, centre of mass (l/2, 0, 0), inertia about it J − m (l/2)² (J about
  the joint), on the ``PinJoint`` ``hinge``; coordinate ``alpha`` (0 = along +x, positive
  = flexion, range = the working range). Gravity (0, −g, 0) or 0. A tip mass M_L (the
  plant's plus a scenario's ``load_mass`` loads): the point mass ``tip_load`` welded at
  (l, 0, 0), so that the lever keeps Table 1's values.
* ``pulley``: a ``WrapCylinder`` of radius r on the joint axis, on the lever. Each muscle
  runs from x = −D along y = −r (``extensor``, under the pulley) or y = +r (``flexor``,
  over it) to a via point by the pulley, wraps over it, and ends on a lever anchor at
  radius 1.02 r. While wrapped its length is exactly linear in α: dL1/dα = +r,
  dL2/dα = −r (OpenSim's moment arms −dL/dα: −r and +r; torque r (F2 − F1), eq. 8) over
  about 157° centred on the working range (:attr:`OsimMapping.exact_range`).
* The stops: a ``CoordinateLimitForce`` ``stops``, our stiffness and damping phased in
  over 0.1° (its damping, unlike ours, is not clamped to push only).
* ``extensor``/``flexor``: ``DeGrooteFregly2016Muscle``, rigid tendon, no pennation, no
  fibre damping; the tendon slack length makes the fibre length L0 + ΔL with
  ΔL = L_off ± r α (eq. 1), so ΔL = 0 is the optimum, l̃ = 1 + ΔL/L0.
  ``max_isometric_force`` = F_max; ``max_contraction_velocity`` = V_max/L0 [L0/s];
  ``passive_fiber_strain_at_one_norm_force`` = p_L0/(√K_p L0), where our K_p (ΔL/p_L0)²
  reaches 1 (K_p = 0: passive off). Activation: a = u (the paper) →
  ``ignore_activation_dynamics`` (activation = control); ``degroote2016`` → the same law
  and constants (OpenSim 4.6 keeps the first DeGroote muscle's constants for all; ours
  are shared); ``first_order`` → DeGroote's law, same constants (same steady state).
* L0: DeGroote's active curve is three Gaussians in l̃, ours the parabola
  1 − (ΔL/w_L0)². ``fit="range"`` (default) minimises their RMS difference over the
  lengths the muscle goes through in the working range; ``fit="curvature"`` matches the
  curvature at ΔL = 0: L0 = w_L0 √(−f''(1)/2) = 2.424 w_L0.

Agreement, paper preset (``tests/test_interop_opensim.py`` measures it with OpenSim):

* By construction: moment arms (1e-17 m from r), fibre lengths, the active force
  a F_max at ΔL = 0; F_V = 1 at rest and 0 at V_max; passive F_max at the same stretch.
* At ΔL = 0 the force is 1.8 % high: DeGroote's passive curve is 0.0183 at l̃ = 1, ours 0.
* Active F-L, ``"range"`` (L0 = 0.181, 0.122 m): within 0.018 (M1) and 0.058 (M2) F_max
  over the range; ``"curvature"`` (0.194, 0.145 m): 0.029 and 0.243 (M2 near α_max, where
  our parabola ends and the Gaussians do not). Net torque, a1, a2 ∈ {0, ½, 1}: within
  2.0 Nm (``"curvature"``: 9.0 Nm); r F_max = 24 and 36 Nm. DeGroote's slope at l̃ = 1 is
  0.16, ours 0; K at full co-activation differs most near α_max: 6.4 against 33.3 Nm/rad
  at π/4. :meth:`OsimMapping.notes` gives these numbers for any plant.
* F-V (in motion only): slope at rest 2.45/V_max, ours 6/V_max shortening and 31/V_max
  lengthening (2.4x to 13x less viscosity); at V = ±V_max/2: 0.23 and 1.59, ours 0.14, 1.78.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from antagonist._version import __version__
from antagonist.errors import ValidationError
from antagonist.interop import degroote as dg
from antagonist.model.joint import joint_stiffness
from antagonist.model.muscle import force_length_active
from antagonist.model.parameters import MuscleParams, PlantParams
from antagonist.outputs import atomic_path

__all__ = ["FITS", "OsimMapping", "OsimMuscle", "import_opensim", "osim_mapping", "to_osim"]

#: How L0 is chosen (module docstring).
FITS = ("range", "curvature")

_ANCHOR = 1.02  # radius of the via points and the lever's anchor [pulley radii]
_SLACK = 0.10  # the shorter tendon slack length [m]
_TRANSITION = 0.1  # CoordinateLimitForce transition [deg]
_INSTALL = 'pip install "antagonist[opensim]"'
_ACTIVATION = {"none": "none, activation = control", "degroote2016": "De Groote 2016, same law and constants",
               "first_order": "De Groote 2016's law with our time constants"}  # fmt: skip


@dataclass(frozen=True)
class OsimMuscle:
    """One muscle as OpenSim gets it; lengths [m], points (x, y, z) [m]."""

    name: str  #: "extensor" (M1) or "flexor" (M2)
    sign: int  #: dL/dα = sign · r: +1 (M1), −1 (M2)
    params: MuscleParams
    optimal_fiber_length: float  #: L0
    tendon_slack_length: float
    max_contraction_velocity: float  #: V_max / L0 [L0/s]
    passive_strain: float | None  #: passive_fiber_strain_at_one_norm_force; None: passive off
    origin: tuple[float, float, float]  #: in ground
    via: tuple[float, float, float]  #: in ground, by the pulley
    insertion: tuple[float, float, float]  #: in the lever's frame
    fiber_range: tuple[float, float]  #: l̃ over the working range
    fl_rms: float  #: RMS difference of the active F-L curves over the working range [F_max]
    fl_max: float  #: the largest difference there [F_max]

    def delta_l(self, alpha, r):
        """ΔL [m] of eq. (1) at angle(s) α [rad], pulley radius r [m]."""
        return self.params.l_off + self.sign * r * np.asarray(alpha, dtype=float)

    def force(self, delta_l, a):
        """The OpenSim muscle's force [N] at rest: F_max (a f(l̃) + f_p(l̃)), l̃ = 1 + ΔL/L0."""
        x = 1.0 + np.asarray(delta_l, dtype=float) / self.optimal_fiber_length
        passive = 0.0 if self.passive_strain is None else dg.passive_force_length(x, self.passive_strain)
        return self.params.f_max * (a * dg.active_force_length(x) + passive)


@dataclass(frozen=True)
class OsimMapping:
    """What :func:`to_osim` writes, as numbers."""

    name: str
    plant: PlantParams
    tip_mass: float  #: M_L [kg]
    alpha0: float  #: the coordinate's default value [rad]
    omega0: float  #: its default speed [rad/s]
    fit: str
    exact_range: tuple[float, float]  #: α [rad] where both moment arms are exactly r
    extensor: OsimMuscle
    flexor: OsimMuscle

    @property
    def muscles(self) -> tuple[OsimMuscle, OsimMuscle]:
        return (self.extensor, self.flexor)

    def properties(self, m: OsimMuscle) -> dict:
        """The DeGrooteFregly2016Muscle properties :func:`to_osim` sets on ``m``."""
        act = self.plant.activation_dynamics
        out = {
            "max_isometric_force": m.params.f_max,
            "optimal_fiber_length": m.optimal_fiber_length,
            "tendon_slack_length": m.tendon_slack_length,
            "max_contraction_velocity": m.max_contraction_velocity,
            "pennation_angle_at_optimal": 0.0,
            "ignore_tendon_compliance": True,
            "fiber_damping": 0.0,
            "active_force_width_scale": 1.0,
            "ignore_passive_fiber_force": m.passive_strain is None,
            "ignore_activation_dynamics": not act.enabled,
        }
        if m.passive_strain is not None:
            out["passive_fiber_strain_at_one_norm_force"] = m.passive_strain
        if act.enabled:
            out.update(activation_time_constant=act.tau_act, deactivation_time_constant=act.tau_deact)
            out["activation_dynamics_smoothing"] = act.smoothing
        return out

    def torque(self, alpha, a1, a2):
        """The OpenSim model's net muscle torque [Nm] at rest, r (F2 − F1), from its curves."""
        r, e, f = self.plant.joint.radius, self.extensor, self.flexor
        return r * (f.force(f.delta_l(alpha, r), a2) - e.force(e.delta_l(alpha, r), a1))

    def notes(self) -> list[str]:
        """The mapping's known differences, with this plant's numbers."""
        j, m1, (lo, hi) = self.plant.joint, self.plant.extensor, self.exact_range
        r = j.radius
        alpha, h = np.linspace(j.alpha_min, j.alpha_max, 211), 1e-6
        k_osim = -(self.torque(alpha + h, 1, 1) - self.torque(alpha - h, 1, 1)) / (2 * h)
        dk = k_osim - joint_stiffness(self.plant, alpha, 0.0, 1.0, 1.0)
        i = int(np.argmax(np.abs(dk)))
        fv0, lengthening = dg.FV_SLOPE_AT_REST, (m1.n_n - 1.0) * (1.0 + 7.56 * m1.k_v)
        strain = next((m.passive_strain for m in self.muscles if m.passive_strain), None)
        out = [
            f"moment arms exactly r = {r:g} m while the paths wrap the pulley, alpha in [{lo:.3f}, {hi:.3f}] rad "
            f"(working range [{j.alpha_min:.3f}, {j.alpha_max:.3f}])",
            "equal by construction: fibre length L0 + dL (rigid tendon), active force a F_max at dL = 0, "
            "F_V = 1 at rest and 0 at V = V_max, passive force F_max at the same stretch",
            f"passive force at dL = 0: {float(dg.passive_force_length(1.0, strain)):.4f} F_max (DeGroote), ours 0"
            if strain
            else "passive force: off (K_p = 0)",
        ]
        out += [
            f"{m.name}: L0 = {m.optimal_fiber_length:.4f} m ({self.fit} fit), normalised fibre length "
            f"{m.fiber_range[0]:.3f} to {m.fiber_range[1]:.3f} over the working range; active F-L differs by "
            f"{m.fl_rms:.3f} RMS, {m.fl_max:.3f} at most ({m.fl_max * m.params.f_max * r:.2f} Nm at a = 1)"
            for m in self.muscles
        ]
        out += [
            f"stiffness at a1 = a2 = 1, rest: differs by up to {abs(dk[i]):.1f} Nm/rad, at alpha = {alpha[i]:.3f} "
            f"(OpenSim {k_osim[i]:.1f})",
            f"F-V slope at rest: DeGroote {fv0:.2f}/V_max, ours {1 + m1.k_v:.2f}/V_max shortening and "
            f"{lengthening:.1f}/V_max lengthening: x{(1 + m1.k_v) / fv0:.1f} to x{lengthening / fv0:.1f} less "
            "viscosity at rest",
            f"stops: CoordinateLimitForce, {j.limits.stiffness:g} Nm/rad and {j.limits.damping:g} Nms/rad phased in "
            f"over {_TRANSITION} deg, damping not clamped"
            if j.limits.enabled
            else "stops: none (limits off)",
            "activation dynamics: " + _ACTIVATION.get(self.plant.activation_dynamics.model, _ACTIVATION["first_order"]),
        ]
        return out

    def summary(self) -> str:
        """One paragraph for people."""
        j, e, f = self.plant.joint, self.extensor, self.flexor
        tip = f", a {self.tip_mass:g} kg tip mass" if self.tip_mass else ""
        return (
            f"A lever (m = {j.mass:g} kg, J = {j.inertia:g} kg m^2 about the joint{tip}) on the PinJoint "
            f"coordinate 'alpha', turned by two DeGrooteFregly2016Muscles with rigid tendons wrapped over a "
            f"{j.radius:g} m pulley (moment arm exactly r for alpha in [{self.exact_range[0]:.2f}, "
            f"{self.exact_range[1]:.2f}] rad). F_max as ours; optimal fibre lengths {e.optimal_fiber_length:.3f} and "
            f"{f.optimal_fiber_length:.3f} m ({self.fit} fit), with dL = 0 at the optimum; the active force-length "
            f"curves differ by up to {e.fl_max:.3f} and {f.fl_max:.3f} F_max over the working range, DeGroote's "
            "passive curve adds 1.8 % F_max at the optimum (ours 0), the force-velocity curves agree only at rest "
            "and at V_max. The comment atop the file lists the differences with their numbers."
        )

    def comment(self) -> str:
        """The XML comment at the top of the file (no "--" in it)."""
        head = [f"Written by antagonist {__version__} from '{self.name}': the lever and muscles of",
                "docs/model.md as an OpenSim 4 model. Differences from antagonist's model:"]  # fmt: skip
        return "\n".join(head + [f"  - {n}" for n in self.notes()]).replace("--", "- -")


def _source(source):
    from antagonist.scenario.model import Scenario

    if isinstance(source, Scenario):
        return source.name, source.plant, source.load_mass, source.initial.alpha, source.initial.omega
    if isinstance(source, PlantParams):
        return "plant", source, source.tip_mass, 0.0, 0.0
    raise TypeError(f"source must be a Scenario or a PlantParams, got {type(source).__name__}")


def osim_mapping(source, *, fit: str = "range") -> OsimMapping:
    """The OpenSim model of a scenario or a plant, as numbers (no OpenSim needed).

    Parameters
    ----------
    source : Scenario or PlantParams
        A scenario gives its plant, its tip mass (the plant's plus its ``load_mass``
        loads), its name and its initial angle and speed.
    fit : {"range", "curvature"}
        How the optimal fibre lengths are chosen (module docstring).

    Examples
    --------
    >>> from antagonist import preset
    >>> m = osim_mapping(preset("paper"))
    >>> round(m.extensor.optimal_fiber_length, 4), round(m.flexor.optimal_fiber_length, 4)
    (0.1815, 0.1222)
    """
    if fit not in FITS:
        raise ValidationError("fit", f"must be one of {', '.join(FITS)}, got {fit!r}")
    name, plant, tip_mass, alpha0, omega0 = _source(source)
    for key, value, allowed in (("tendon.model", plant.tendon.model, "rigid"), ("curves", plant.curves, "paper")):
        if value != allowed:  # else it would be exported as the paper's muscle, silently
            why = f"the OpenSim export maps the paper's muscle only ({key} = {allowed!r}), got {value!r}"
            raise ValidationError(key, why)
    j = plant.joint
    r, lo, hi, point_inertia = j.radius, j.alpha_min, j.alpha_max, j.mass * (j.length / 2) ** 2
    if j.mass <= 0 and tip_mass <= 0:
        # OpenSim (Simbody) refuses a massless body at the end of a chain of joints, even with
        # an inertia; a made-up mass would change the model, so the export is refused.
        raise ValidationError(
            "joint.mass",
            "must be > 0 to export to OpenSim, which needs a body with mass on the PinJoint "
            f"(a massless lever is allowed only with a tip mass), got {j.mass:g}",
        )
    if j.inertia < point_inertia * (1 - 1e-12):
        wanted = f"must be >= m (l/2)^2 = {point_inertia:g} [kg m^2] (mass centre at l/2)"
        raise ValidationError("joint.inertia", f"{wanted}, got {j.inertia:g}")
    # Anchors at radius ρ = r / cos γ: a path leaves the pulley at γ from its anchor, and it
    # wraps (and is the shortest) while its arc is in (0, π − 2γ).
    gamma = min(math.acos(1.0 / _ANCHOR), (math.pi - (hi - lo)) / 4.0)
    if gamma < 1e-3:
        raise ValidationError("joint.alpha_max", f"the working range must be narrower than pi [rad], got {hi - lo:g}")
    rho, mid = r / math.cos(gamma), 0.5 * (lo + hi)
    t = rho * math.sin(gamma)  # tangent length from an anchor to the pulley
    pairs = ((1, plant.extensor, "extensor"), (-1, plant.flexor, "flexor"))
    dl = {s: m.l_off + s * r * np.linspace(lo, hi, 201) for s, m, _ in pairs}
    l0 = {s: dg.optimal_fiber_length(m.w_l0, dl[s], fit) for s, m, _ in pairs}
    # Path length: origin to via (D − t), two tangents (2t), the arc r (π/2 − γ ± (α − mid)).
    at_zero = {s: t + r * (math.pi / 2 - gamma - s * mid) for s in l0}  # at α = 0, less D
    far = max(max(l0[s] + m.l_off - at_zero[s] for s, m, _ in pairs) + _SLACK, t + 0.05)  # D
    muscles = {}
    for s, m, key in pairs:
        diff = dg.active_force_length(1.0 + dl[s] / l0[s]) - force_length_active(dl[s], m.w_l0)
        y = -r if s > 0 else r  # M1 under the pulley, M2 over it
        muscles[key] = OsimMuscle(
            name=key,
            sign=s,
            params=m,
            optimal_fiber_length=l0[s],
            tendon_slack_length=far + at_zero[s] - l0[s] - m.l_off,
            max_contraction_velocity=m.v_max / l0[s],
            passive_strain=m.p_l0 / (math.sqrt(m.k_p) * l0[s]) if m.k_p > 0 else None,
            origin=(-far, y, 0.0),
            via=(-t, y, 0.0),
            insertion=(rho * math.cos(mid), -rho * math.sin(mid), 0.0),
            fiber_range=(float(1 + dl[s].min() / l0[s]), float(1 + dl[s].max() / l0[s])),
            fl_rms=float(np.sqrt(np.mean(diff**2))),
            fl_max=float(np.abs(diff).max()),
        )
    exact = (mid - math.pi / 2 + gamma, mid + math.pi / 2 - gamma)
    return OsimMapping(name, plant, float(tip_mass), float(alpha0), float(omega0), fit, exact, **muscles)


def import_opensim():
    """The ``opensim`` module, or ImportError naming the extra to install."""
    try:
        with warnings.catch_warnings():
            # SWIG bindings warn on import under Python 3.12+ ("builtin type SwigPyPacked has
            # no __module__ attribute"): the binding's warning, not ours.
            warnings.filterwarnings("ignore", r"builtin type [Ss]wig\w* has no __module__", DeprecationWarning)
            import opensim
    except ImportError as err:
        raise ImportError(f"writing OpenSim models needs the optional dependency: {_INSTALL}") from err
    return opensim


def _muscle(osim, mp: OsimMapping, m: OsimMuscle, model, lever, pulley):
    mu = osim.DeGrooteFregly2016Muscle()
    mu.setName(m.name)
    for key, value in mp.properties(m).items():
        getattr(mu, f"set_{key}")(value)
    for part, frame, point in (("origin", model.getGround(), m.origin), ("via", model.getGround(), m.via)):
        mu.addNewPathPoint(f"{m.name}_{part}", frame, osim.Vec3(*point))
    mu.addNewPathPoint(f"{m.name}_insertion", lever, osim.Vec3(*m.insertion))
    path = mu.updGeometryPath()
    path.addPathWrap(pulley)
    wrap = path.updWrapSet().get(0)
    wrap.set_range(0, 2)  # path points 2-3 (1-based): only the via point to the insertion wraps
    wrap.set_range(1, 3)
    return mu


def _build(osim, mp: OsimMapping):
    j, zero = mp.plant.joint, osim.Vec3(0.0)
    model = osim.Model()
    model.setName(mp.name)
    model.set_credits(f"antagonist {__version__}")
    model.setGravity(osim.Vec3(0.0, -j.g if j.gravity else 0.0, 0.0))
    i_com = max(j.inertia - j.mass * (j.length / 2) ** 2, 0.0)
    lever = osim.Body("lever", j.mass, osim.Vec3(j.length / 2, 0, 0), osim.Inertia(0.0, i_com, i_com))
    model.addBody(lever)
    shape = osim.PhysicalOffsetFrame("lever_shape", lever, osim.Transform(osim.Vec3(j.length / 2, 0, 0)))
    lever.addComponent(shape)
    shape.attachGeometry(osim.Brick(osim.Vec3(j.length / 2, 0.2 * j.radius, 0.2 * j.radius)))
    hinge = osim.PinJoint("hinge", model.getGround(), zero, zero, lever, zero, zero)
    alpha = hinge.updCoordinate()
    settings = {"Name": "alpha", "RangeMin": j.alpha_min, "RangeMax": j.alpha_max, "DefaultClamped": False}
    for key, value in {**settings, "DefaultValue": mp.alpha0, "DefaultSpeedValue": mp.omega0}.items():
        getattr(alpha, f"set{key}")(value)
    model.addJoint(hinge)
    if mp.tip_mass > 0:
        tip = osim.Body("tip_load", mp.tip_mass, zero, osim.Inertia(0.0))
        model.addBody(tip)
        model.addJoint(osim.WeldJoint("tip_weld", lever, osim.Vec3(j.length, 0, 0), zero, tip, zero, zero))
        tip.attachGeometry(osim.Sphere(0.5 * j.radius))
    pulley = osim.WrapCylinder()
    pulley.setName("pulley")
    pulley.set_radius(j.radius)
    pulley.set_length(j.radius)
    lever.addWrapObject(pulley)
    if j.limits.enabled:
        k, b = (x * math.pi / 180 for x in (j.limits.stiffness, j.limits.damping))  # per degree
        hi, lo = math.degrees(j.alpha_max), math.degrees(j.alpha_min)
        stops = osim.CoordinateLimitForce("alpha", hi, k, lo, k, b, _TRANSITION)
        stops.setName("stops")
        model.addForce(stops)
    for m in mp.muscles:
        model.addForce(_muscle(osim, mp, m, model, lever, pulley))
    model.finalizeConnections()
    return model


def to_osim(source, path, *, fit: str = "range") -> Path:
    """Write the plant of a scenario (or a plant) as an OpenSim 4 model file.

    Parameters
    ----------
    source : Scenario, PlantParams or OsimMapping
        What to export (:func:`osim_mapping`; a mapping is written as it is). Loads
        other than a tip mass, the activations and the controller are not exported.
    path : str or Path
        The ``.osim`` file; written under a temporary name in its folder, then renamed
        over ``path``, so that no reader sees half a file.
    fit : {"range", "curvature"}
        How the optimal fibre lengths are chosen (module docstring).

    Returns ``path``; raises ImportError if the ``opensim`` package is missing.
    """
    mapping = source if isinstance(source, OsimMapping) else osim_mapping(source, fit=fit)
    text = os.fspath(path)
    if not text.strip() or text.endswith(("/", os.sep)) or Path(text).name in ("", ".", ".."):
        raise ValidationError("path", f"must name a file, got {text!r}")
    osim = import_opensim()
    path = Path(text)
    model = _build(osim, mapping)
    with atomic_path(path) as tmp:
        if not model.printToXML(str(tmp)):
            raise OSError(f"OpenSim could not write {tmp}")
        head, sep, body = tmp.read_text(encoding="utf-8").partition("?>")
        comment = f"<!--\n{mapping.comment()}\n-->"
        tmp.write_text(f"{head}{sep}\n{comment}{body}" if sep else f"{comment}\n{head}", encoding="utf-8")
    return path
