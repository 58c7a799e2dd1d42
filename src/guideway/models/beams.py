"""Flexible elevated guideway beams [NMI92 §5, App. B; docs/models.md §5.1].

Bernoulli-Euler beams ``EI y'''' + rho_a y_tt + b y_t = f(X, t)`` on piers, in modal
coordinates ``y(X, t) = sum_m eta_m(t) Phi_m(X)`` with ``int_0^{L_b} Phi_m^2 dX = L_b`` (the
normalisation of docs/models.md §5, ``int_0^1 phi_m^2 dx = 1``) and modal damping ``zeta_m``::

    rho_a L_b (eta_m'' + 2 zeta_m w_m eta_m' + w_m^2 eta_m) = int_0^{L_b} f Phi_m dX

Deflection ``y`` is positive **downward** (the study's convention for deflection; the
guideway surface elevation seen by a vehicle is lowered by ``y``).

* :class:`Span` — span length and section properties; :meth:`Span.from_scales` from the
  study's scales ``y* = 2 W L_s^3/(pi^4 EI)`` and ``f* = (pi/(2 L_s^2)) sqrt(EI/rho_a)``.
* :class:`ContinuousBeam` — ``n_spans`` equal spans, pinned at both ends and continuous over
  intermediate piers (rigid, or elastic with ``pier_stiffness_n_per_m``). One span uses the
  closed form ``Phi = sqrt(2) sin(m pi X/L_s)``, ``w_m = m^2 2 pi f*``; otherwise modes are
  computed (Hermite finite elements, consistent mass) and verified against the closed forms
  of docs/models.md §5.1 in the tests.
* :class:`Guideway` — a chain of identical beams, one after the other.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import numpy.typing as npt
import scipy.linalg

from guideway.errors import (
    GuidewayValueError,
    check_finite,
    check_in_range,
    check_nonnegative,
    check_positive,
)

__all__ = ["BeamModes", "ContinuousBeam", "Guideway", "RayleighDamping", "Span"]

FloatArray = npt.NDArray[np.float64]


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class Span:
    """One span: length ``L_s`` [m], bending stiffness ``EI`` [N m^2], mass per length
    ``rho_a`` [kg/m], modal damping ratio ``zeta`` (0.02 in the study, docs/models.md §5.1)."""

    span_length_m: float = 25.0
    bending_stiffness_n_m2: float
    mass_per_length_kg_m: float
    damping_ratio: float = 0.02

    def __post_init__(self) -> None:
        for name in ("span_length_m", "bending_stiffness_n_m2", "mass_per_length_kg_m"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(
            self, "damping_ratio", check_in_range("damping_ratio", self.damping_ratio, 0.0, 1.0)
        )

    @classmethod
    def from_scales(
        cls,
        *,
        span_length_m: float,
        y_star_m: float,
        f_star_hz: float,
        vehicle_weight_n: float,
        damping_ratio: float = 0.02,
    ) -> Span:
        """The span whose scales are ``y*`` [m] for a vehicle of weight ``W`` [N] and ``f*`` [Hz]:
        ``EI = 2 W L^3/(pi^4 y*)``, ``rho_a = EI (pi/(2 L^2 f*))^2``. ``W`` is the weight of
        one car with everything it carries: its *total* mass (body and magnet modules,
        ``Car.total_mass``) times ``g`` (docs/models.md §5.1)."""
        length = check_positive("span_length_m", span_length_m)
        ei = (
            2.0
            * check_positive("vehicle_weight_n", vehicle_weight_n)
            * length**3
            / (math.pi**4 * check_positive("y_star_m", y_star_m))
        )
        rho = ei * (math.pi / (2.0 * length**2 * check_positive("f_star_hz", f_star_hz))) ** 2
        return cls(
            span_length_m=length,
            bending_stiffness_n_m2=ei,
            mass_per_length_kg_m=rho,
            damping_ratio=damping_ratio,
        )

    @property
    def f_star_hz(self) -> float:
        """First-mode frequency of the simply supported span [Hz]."""
        return (math.pi / (2.0 * self.span_length_m**2)) * math.sqrt(
            self.bending_stiffness_n_m2 / self.mass_per_length_kg_m
        )

    def y_star_m(self, vehicle_weight_n: float) -> float:
        """Static scale ``y* = 2 W L_s^3 / (pi^4 EI)`` [m], ``W`` [N] the weight of one car
        (total mass times ``g``)."""
        return (
            2.0
            * vehicle_weight_n
            * self.span_length_m**3
            / (math.pi**4 * self.bending_stiffness_n_m2)
        )

    def crossing_frequency_ratio(self, speed_m_per_s: float) -> float:
        """``V_c = (v / L_s) / f*``."""
        return speed_m_per_s / self.span_length_m / self.f_star_hz


@dataclasses.dataclass(frozen=True, eq=False)
class BeamModes:
    """Natural frequencies [rad/s] and mode shapes of a beam of length ``length_m``.

    ``shape(X)`` returns ``Phi_m(X)`` (n_modes, ...) with ``Phi = 0`` outside ``[0, L_b]``;
    ``pad_average(X, L_p)`` returns ``(1/L_p) int_{X-L_p/2}^{X+L_p/2} Phi_m`` (point value
    for ``L_p = 0``), exactly: by the closed-form antiderivative of the sines, or of the
    piecewise-cubic finite-element shapes (``_node_integrals``: ``int_0^{X_i} Phi_m`` at
    every node ``X_i``, filled in from ``_nodes`` and ``_dofs`` when not given).
    """

    length_m: float
    omega: FloatArray
    damping_ratio: FloatArray
    mass_per_length_kg_m: float
    _closed_form_span: float | None = None
    _nodes: FloatArray | None = None
    _dofs: FloatArray | None = None  # (n_nodes, 2, n_modes): deflection and slope
    _node_integrals: FloatArray | None = None  # (n_nodes, n_modes)

    def __post_init__(self) -> None:
        if self._nodes is not None and self._dofs is not None and self._node_integrals is None:
            object.__setattr__(self, "_node_integrals", _node_integrals(self._nodes, self._dofs))

    @property
    def n_modes(self) -> int:
        return int(self.omega.size)

    def shape(self, x_m: npt.ArrayLike) -> FloatArray:
        return self._evaluate(x_m, 0)

    def slope(self, x_m: npt.ArrayLike) -> FloatArray:
        """``dPhi_m/dX`` [1/m]."""
        return self._evaluate(x_m, 1)

    def curvature(self, x_m: npt.ArrayLike) -> FloatArray:
        """``d^2 Phi_m/dX^2`` [1/m^2] (bending moment ``-EI y''``)."""
        return self._evaluate(x_m, 2)

    def _evaluate(self, x_m: npt.ArrayLike, derivative: int) -> FloatArray:
        x = np.asarray(x_m, dtype=float)
        inside = (x >= 0.0) & (x <= self.length_m)
        if self._closed_form_span is not None:
            m = np.arange(1, self.n_modes + 1).reshape((-1,) + (1,) * x.ndim)
            k = m * np.pi / self._closed_form_span
            arg = k * x[None]
            if derivative == 0:
                out = math.sqrt(2.0) * np.sin(arg)
            elif derivative == 1:
                out = math.sqrt(2.0) * k * np.cos(arg)
            else:
                out = -math.sqrt(2.0) * k**2 * np.sin(arg)
            return np.asarray(np.where(inside[None], out, 0.0), dtype=float)
        assert self._nodes is not None
        assert self._dofs is not None
        nodes = self._nodes
        xc = np.clip(x, 0.0, self.length_m)
        e = np.clip(np.searchsorted(nodes, xc, side="right") - 1, 0, nodes.size - 2)
        h = nodes[e + 1] - nodes[e]
        s = (xc - nodes[e]) / h
        if derivative == 0:
            n1, n2 = 1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3)
            n3, n4 = 3 * s**2 - 2 * s**3, h * (-(s**2) + s**3)
        elif derivative == 1:
            n1, n2 = (-6 * s + 6 * s**2) / h, 1 - 4 * s + 3 * s**2
            n3, n4 = (6 * s - 6 * s**2) / h, -2 * s + 3 * s**2
        else:
            n1, n2 = (-6 + 12 * s) / h**2, (-4 + 6 * s) / h
            n3, n4 = (6 - 12 * s) / h**2, (-2 + 6 * s) / h
        d = self._dofs
        out = (
            n1[None] * np.moveaxis(d[e, 0], -1, 0)
            + n2[None] * np.moveaxis(d[e, 1], -1, 0)
            + n3[None] * np.moveaxis(d[e + 1, 0], -1, 0)
            + n4[None] * np.moveaxis(d[e + 1, 1], -1, 0)
        )
        return np.asarray(np.where(inside[None], out, 0.0), dtype=float)

    def pad_slope(self, x_m: npt.ArrayLike, pad_length_m: float) -> FloatArray:
        """``d/dX`` of :meth:`pad_average`: ``(Phi(X + L_p/2) - Phi(X - L_p/2)) / L_p``."""
        x = np.asarray(x_m, dtype=float)
        if pad_length_m <= 0.0:
            return self.slope(x)
        half = 0.5 * pad_length_m
        return (self.shape(x + half) - self.shape(x - half)) / pad_length_m

    def pad_average_and_slope(
        self, x_m: npt.ArrayLike, pad_length_m: float
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`pad_average` and :meth:`pad_slope` together (the coupled solver needs
        both at every step). For the closed-form modes ``sqrt(2) sin(m pi X / L)`` the
        ``cos, sin`` of every mode come from powers of ``exp(i pi X / L)`` (two
        exponentials per point instead of four sines and cosines per mode and point)."""
        x = np.asarray(x_m, dtype=float)
        if self._closed_form_span is None or pad_length_m <= 0.0:
            return self.pad_average(x, pad_length_m), self.pad_slope(x, pad_length_m)
        half, span = 0.5 * pad_length_m, self._closed_form_span
        ends = np.stack(
            [np.clip(x - half, 0.0, self.length_m), np.clip(x + half, 0.0, self.length_m)]
        )
        rot = np.exp(1j * (np.pi / span) * ends)
        powers = np.cumprod(np.broadcast_to(rot, (self.n_modes, *rot.shape)), axis=0)
        k = (np.arange(1, self.n_modes + 1) * np.pi / span).reshape((-1,) + (1,) * x.ndim)
        scale = math.sqrt(2.0) / pad_length_m
        average = scale * (powers[:, 0].real - powers[:, 1].real) / k
        return average, scale * (powers[:, 1].imag - powers[:, 0].imag)

    def pad_average(self, x_m: npt.ArrayLike, pad_length_m: float) -> FloatArray:
        """``(1/L_p) int_{X-L_p/2}^{X+L_p/2} Phi_m dX'`` (n_modes, ...), ``Phi = 0`` outside
        the beam, exactly: ``(I(b) - I(a)) / L_p`` with ``I`` the antiderivative (``-cos``
        of the sines; the quartics of the finite-element shapes, :meth:`_fe_integral`) and
        ``a, b`` the pad's ends clipped to ``[0, L_b]``. ``Phi_m(X)`` for ``L_p = 0``."""
        x = np.asarray(x_m, dtype=float)
        if pad_length_m <= 0.0:
            return self.shape(x)
        half = 0.5 * pad_length_m
        if self._closed_form_span is not None:
            span = self._closed_form_span
            a = np.clip(x - half, 0.0, self.length_m)
            b = np.clip(x + half, 0.0, self.length_m)
            m = np.arange(1, self.n_modes + 1).reshape((-1,) + (1,) * x.ndim)
            k = m * np.pi / span
            val = math.sqrt(2.0) * (np.cos(k * a[None]) - np.cos(k * b[None])) / k
            return np.asarray(val / pad_length_m, dtype=float)
        return self._fe_integral(x - half, x + half) * (1.0 / pad_length_m)

    def _fe_integral(self, lo: FloatArray, hi: FloatArray) -> FloatArray:
        """``int_lo^hi Phi_m`` (n_modes, ...) of the finite-element shapes, zero outside
        ``[0, L_b]``: ``I(b) - I(a)`` with ``a, b`` the ends clipped to the beam and
        ``I(X) = int_0^X Phi_m`` = the node integral at the start of ``X``'s element plus the
        quartic within it (:func:`_element_integrals`); the node integrals cancel exactly
        when both ends are in one element."""
        assert self._nodes is not None
        assert self._dofs is not None
        assert self._node_integrals is not None
        ea, qa = _element_integrals(self._nodes, np.clip(lo, 0.0, self.length_m))
        eb, qb = _element_integrals(self._nodes, np.clip(hi, 0.0, self.length_m))
        d, prefix = self._dofs, self._node_integrals

        def modes_first(a: FloatArray) -> FloatArray:
            return np.moveaxis(a, -1, 0)

        def local(e: npt.NDArray[np.intp], q: tuple[FloatArray, ...]) -> FloatArray:
            return (
                q[0][None] * modes_first(d[e, 0]) + q[1][None] * modes_first(d[e, 1])
                + q[2][None] * modes_first(d[e + 1, 0]) + q[3][None] * modes_first(d[e + 1, 1])
            )  # fmt: skip

        nodes_part = modes_first(prefix[eb]) - modes_first(prefix[ea])
        return np.asarray(nodes_part + (local(eb, qb) - local(ea, qa)), dtype=float)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class RayleighDamping:
    """Rayleigh (proportional) beam damping ``C = alpha M + beta K``: modal ratios
    ``zeta_m = alpha / (2 w_m) + beta w_m / 2``.

    Give ``alpha_per_s`` and/or ``beta_s`` directly, or two target ratios at two modes with
    :meth:`from_ratios` (``alpha, beta`` then solve ``zeta_i, zeta_j`` at ``w_i, w_j``; the
    other modes' ratios follow from the formula).
    """

    alpha_per_s: float = 0.0
    beta_s: float = 0.0
    targets: tuple[tuple[int, float], tuple[int, float]] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha_per_s", check_nonnegative("alpha_per_s", self.alpha_per_s))
        object.__setattr__(self, "beta_s", check_nonnegative("beta_s", self.beta_s))
        if self.targets is None:
            if self.alpha_per_s == 0.0 and self.beta_s == 0.0:
                raise GuidewayValueError(
                    "rayleigh", (0.0, 0.0), "needs alpha_per_s > 0 or beta_s > 0 (or target ratios)"
                )
            return
        if self.alpha_per_s or self.beta_s:
            raise GuidewayValueError(
                "rayleigh", self.targets, "give alpha/beta or target ratios, not both"
            )
        try:
            (m1, z1), (m2, z2) = self.targets
        except (TypeError, ValueError):
            raise GuidewayValueError(
                "rayleigh_ratios", self.targets, "must be two [mode, ratio] pairs"
            ) from None
        for name, m in (("mode", m1), ("mode", m2)):
            if isinstance(m, bool) or not isinstance(m, int) or m < 1:
                raise GuidewayValueError(f"rayleigh_ratios.{name}", m, "must be an integer >= 1")
        if m1 == m2:
            raise GuidewayValueError("rayleigh_ratios", self.targets, "needs two different modes")
        z1 = check_in_range("rayleigh_ratios.ratio", z1, 0.0, 1.0)
        z2 = check_in_range("rayleigh_ratios.ratio", z2, 0.0, 1.0)
        object.__setattr__(self, "targets", ((m1, z1), (m2, z2)))

    @classmethod
    def from_ratios(
        cls, mode_1: int, ratio_1: float, mode_2: int, ratio_2: float
    ) -> RayleighDamping:
        """Rayleigh damping with ratio ``ratio_1`` at mode ``mode_1`` (1-based) and
        ``ratio_2`` at ``mode_2``."""
        return cls(targets=((mode_1, ratio_1), (mode_2, ratio_2)))

    def ratios(self, omega: FloatArray) -> FloatArray:
        """Modal damping ratios at the natural frequencies ``omega`` [rad/s]."""
        alpha, beta = self.alpha_per_s, self.beta_s
        if self.targets is not None:
            (m1, z1), (m2, z2) = self.targets
            n = omega.size
            if max(m1, m2) > n:
                raise GuidewayValueError(
                    "rayleigh_ratios", self.targets, f"modes must be retained (n_modes = {n})"
                )
            w1, w2 = float(omega[m1 - 1]), float(omega[m2 - 1])
            alpha, beta = np.linalg.solve(
                np.array([[0.5 / w1, 0.5 * w1], [0.5 / w2, 0.5 * w2]]), np.array([z1, z2])
            )
            if alpha < 0 or beta < 0:
                raise GuidewayValueError(
                    "rayleigh_ratios", self.targets,
                    f"give alpha = {alpha:.3g} 1/s, beta = {beta:.3g} s: both must be >= 0",
                )  # fmt: skip
        return np.asarray(alpha / (2.0 * omega) + 0.5 * beta * omega, dtype=float)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class ContinuousBeam:
    """``n_spans`` equal spans continuous over intermediate piers, pinned at both ends.

    Parameters
    ----------
    span
        Section and length of every span.
    n_spans
        Number of spans (1: simply supported, closed-form modes).
    n_modes
        Modes retained.
    pier_stiffness_n_per_m
        Vertical stiffness of the intermediate piers/bearings [N/m]; None for rigid piers.
    elements_per_span
        Finite elements per span for computed modes (``n_spans > 1`` or elastic piers).
    damping_ratios
        Modal damping ratio of each retained mode (one per mode), replacing the span's
        single ``damping_ratio``.
    rayleigh
        :class:`RayleighDamping`, replacing the span's ``damping_ratio``: ``zeta_m = alpha /
        (2 w_m) + beta w_m / 2``.
    """

    span: Span
    n_spans: int = 1
    n_modes: int = 8
    pier_stiffness_n_per_m: float | None = None
    elements_per_span: int = 32
    damping_ratios: tuple[float, ...] | None = None
    rayleigh: RayleighDamping | None = None

    def __post_init__(self) -> None:
        for name, low in (("n_spans", 1), ("n_modes", 1), ("elements_per_span", 4)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise GuidewayValueError(name, value, f"must be an integer >= {low}")
        if self.pier_stiffness_n_per_m is not None:
            check_positive("pier_stiffness_n_per_m", self.pier_stiffness_n_per_m)
        if self.damping_ratios is not None and self.rayleigh is not None:
            raise GuidewayValueError(
                "damping_ratios", self.damping_ratios, "give damping_ratios or rayleigh, not both"
            )
        if self.damping_ratios is not None:
            ratios = tuple(self.damping_ratios)
            if len(ratios) != self.n_modes:
                raise GuidewayValueError(
                    "damping_ratios", list(ratios),
                    f"needs one ratio per retained mode ({self.n_modes}, n_modes)",
                )  # fmt: skip
            ratios = tuple(
                check_in_range(f"damping_ratios[{i}]", z, 0.0, 1.0) for i, z in enumerate(ratios)
            )
            object.__setattr__(self, "damping_ratios", ratios)
        if self.rayleigh is not None and not isinstance(self.rayleigh, RayleighDamping):
            raise GuidewayValueError("rayleigh", self.rayleigh, "must be a RayleighDamping")

    @property
    def length_m(self) -> float:
        return self.span.span_length_m * self.n_spans

    def modes(self) -> BeamModes:
        """Natural frequencies and shapes (cached per beam; the arrays are read-only, since
        every later call hands out the same objects)."""
        return _read_only(_modes(self))


def _element_integrals(
    nodes: FloatArray, x: FloatArray
) -> tuple[npt.NDArray[np.intp], tuple[FloatArray, ...]]:
    """Element ``e`` of each ``x`` in ``[0, L_b]`` and the integrals from its start node to
    ``x`` of the four Hermite shape functions, ``h int_0^s N_i``, ``s = (x - X_e)/h``::

        h (s - s^3 + s^4/2),  h^2 (s^2/2 - 2 s^3/3 + s^4/4),  h (s^3 - s^4/2),
        h^2 (-s^3/3 + s^4/4)

    (weights of the start node's deflection and slope, then the end node's)."""
    e = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, nodes.size - 2)
    h = nodes[e + 1] - nodes[e]
    return e, _hermite_integrals(h, (x - nodes[e]) / h)


def _hermite_integrals(h: FloatArray, s: FloatArray) -> tuple[FloatArray, ...]:
    """The four integrals of :func:`_element_integrals` for element lengths ``h``, ``s``."""
    s2 = s * s
    s3 = s2 * s
    return (
        h * s * (1.0 + s2 * (-1.0 + 0.5 * s)),
        h * h * s2 * (0.5 + s * (-2.0 / 3.0 + 0.25 * s)),
        h * s3 * (1.0 - 0.5 * s),
        h * h * s3 * (-1.0 / 3.0 + 0.25 * s),
    )


def _node_integrals(nodes: FloatArray, dofs: FloatArray) -> FloatArray:
    """``int_0^{X_i} Phi_m`` at every node ``(n_nodes, n_modes)``: the prefix sums of the
    element integrals ``h (w_e + w_{e+1})/2 + h^2 (theta_e - theta_{e+1})/12`` (evaluated by
    :func:`_element_integrals` at ``s = 1``, the same polynomials as within an element)."""
    h = np.diff(nodes)
    e = np.arange(h.size)
    q = _hermite_integrals(h, np.ones_like(h))
    whole = (
        q[0][:, None] * dofs[e, 0] + q[1][:, None] * dofs[e, 1]
        + q[2][:, None] * dofs[e + 1, 0] + q[3][:, None] * dofs[e + 1, 1]
    )  # fmt: skip
    out = np.zeros((nodes.size, dofs.shape[2]))
    out[1:] = np.cumsum(whole, axis=0)
    return out


def _read_only(modes: BeamModes) -> BeamModes:
    """``modes`` with every array field made read-only (``setflags(write=False)``)."""
    for field in dataclasses.fields(modes):
        value = getattr(modes, field.name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return modes


@functools.lru_cache(maxsize=64)
def _modes(beam: ContinuousBeam) -> BeamModes:
    span = beam.span
    ei, rho, length = span.bending_stiffness_n_m2, span.mass_per_length_kg_m, span.span_length_m
    if beam.n_spans == 1 and beam.pier_stiffness_n_per_m is None:
        m = np.arange(1, beam.n_modes + 1)
        omega = np.asarray((m * np.pi / length) ** 2 * math.sqrt(ei / rho), dtype=float)
        return BeamModes(
            length_m=length, omega=omega, damping_ratio=_ratios(beam, omega),
            mass_per_length_kg_m=rho,
            _closed_form_span=length,
        )  # fmt: skip
    n_el = beam.elements_per_span * beam.n_spans
    nodes = np.linspace(0.0, beam.length_m, n_el + 1)
    h = nodes[1] - nodes[0]
    ke = (ei / h**3) * np.array(
        [[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
         [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]]
    )  # fmt: skip
    me = (rho * h / 420) * np.array(
        [[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
         [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]]
    )  # fmt: skip
    n_dof = 2 * (n_el + 1)
    k_glob = np.zeros((n_dof, n_dof))
    m_glob = np.zeros((n_dof, n_dof))
    for e in range(n_el):
        idx = slice(2 * e, 2 * e + 4)
        k_glob[idx, idx] += ke
        m_glob[idx, idx] += me
    pier_nodes = [s * beam.elements_per_span for s in range(beam.n_spans + 1)]
    fixed = [2 * pier_nodes[0], 2 * pier_nodes[-1]]
    for p in pier_nodes[1:-1]:
        if beam.pier_stiffness_n_per_m is None:
            fixed.append(2 * p)
        else:
            k_glob[2 * p, 2 * p] += beam.pier_stiffness_n_per_m
    free = np.setdiff1d(np.arange(n_dof), fixed)
    n_modes = min(beam.n_modes, free.size)
    vals, vecs = scipy.linalg.eigh(
        k_glob[np.ix_(free, free)], m_glob[np.ix_(free, free)], subset_by_index=[0, n_modes - 1]
    )
    full = np.zeros((n_dof, n_modes))
    full[free] = vecs
    # normalise: int Phi^2 dX = L_b  <=>  phi^T M phi = rho L_b
    norm = np.sqrt(np.einsum("im,ij,jm->m", full, m_glob, full) / (rho * beam.length_m))
    full /= norm
    # a sign convention: positive deflection at the first interior quarter point
    dofs = full.reshape(n_el + 1, 2, n_modes)
    probe = dofs[max(1, beam.elements_per_span // 4), 0]
    dofs = dofs * np.where(probe < 0, -1.0, 1.0)[None, None, :]
    omega = np.sqrt(np.maximum(vals, 0.0))
    return BeamModes(
        length_m=beam.length_m,
        omega=omega,
        damping_ratio=_ratios(beam, omega),
        mass_per_length_kg_m=rho,
        _nodes=nodes,
        _dofs=dofs,
    )


def _ratios(beam: ContinuousBeam, omega: FloatArray) -> FloatArray:
    """Modal damping ratios: Rayleigh, per mode, or the span's one ratio for every mode."""
    if beam.rayleigh is not None:
        return beam.rayleigh.ratios(omega)
    if beam.damping_ratios is not None:
        return np.asarray(beam.damping_ratios[: omega.size], dtype=float)
    return np.full(omega.size, beam.span.damping_ratio)


@dataclasses.dataclass(frozen=True, kw_only=True, slots=True)
class Guideway:
    """A chain of ``n_beams`` identical beams, the first starting at ``start_m``.

    ``precamber_m`` is an upward parabolic precamber of every span (``4 h xi (1 - xi)``),
    built in to offset the static deflection; it adds to the guideway elevation the
    vehicles see (0 on the rigid approach).
    """

    beam: ContinuousBeam
    n_beams: int = 10
    start_m: float = 0.0
    precamber_m: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.n_beams, bool) or not isinstance(self.n_beams, int) or self.n_beams < 1:
            raise GuidewayValueError("n_beams", self.n_beams, "must be an integer >= 1")
        object.__setattr__(self, "start_m", check_finite("start_m", self.start_m))
        object.__setattr__(self, "precamber_m", check_finite("precamber_m", self.precamber_m))

    def precamber(self, x_m: npt.ArrayLike) -> FloatArray:
        """Precamber elevation [m, up] at ``x_m`` (0 off the chain)."""
        x = np.asarray(x_m, dtype=float)
        span = self.beam.span.span_length_m
        xi = np.mod(x - self.start_m, span) / span
        on = (x >= self.start_m) & (x <= self.end_m)
        return np.asarray(np.where(on, 4.0 * self.precamber_m * xi * (1.0 - xi), 0.0), dtype=float)

    def precamber_gradient(self, x_m: npt.ArrayLike) -> FloatArray:
        x = np.asarray(x_m, dtype=float)
        span = self.beam.span.span_length_m
        xi = np.mod(x - self.start_m, span) / span
        on = (x >= self.start_m) & (x <= self.end_m)
        return np.asarray(
            np.where(on, 4.0 * self.precamber_m * (1.0 - 2.0 * xi) / span, 0.0), dtype=float
        )

    @property
    def length_m(self) -> float:
        return self.beam.length_m * self.n_beams

    @property
    def end_m(self) -> float:
        return self.start_m + self.length_m

    def beam_starts_m(self) -> FloatArray:
        return np.asarray(self.start_m + self.beam.length_m * np.arange(self.n_beams), dtype=float)

    def midspans_m(self) -> FloatArray:
        """Midspan positions of every span of the chain [m]."""
        span = self.beam.span.span_length_m
        n = self.beam.n_spans * self.n_beams
        return np.asarray(self.start_m + span * (np.arange(n) + 0.5), dtype=float)
