"""Band integrals of response spectra: exact partial fractions, and vectorised adaptive
Gauss-Kronrod quadrature.

Two schemes, both accurate far beyond the 1e-6 the study needs:

1. :func:`rational_band_integral` — exact. For ``H(s) = D + sum_k R_k/(s - p_k)`` (a
   state-space model with distinct, stable poles), writing ``alpha_k = -j p_k``::

       |H(jw)|^2 = |D|^2 + 2 Re(conj(D) sum_k R_k / (j (w - alpha_k)))
                   + sum_kl R_k conj(R_l) / ((w - alpha_k)(w - conj(alpha_l)))

   and every term has a closed-form integral in logarithms::

       int dw/(w - a)               = log(w - a)
       int dw/((w - a)(w - b))      = [log(w - a) - log(w - b)] / (a - b)

   (the principal logarithm is continuous along the real axis because no stable pole
   sits on it). Cost: one small eigen-decomposition per design, no frequency grid.
2. :func:`adaptive_band_integral` — for spectra that are not rational (delayed inputs of
   a finite-length car, finite pads): globally adaptive G7/K15 quadrature on panels that
   start at the resonances, all panels of an iteration evaluated in one vectorised call.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from guideway.errors import SolverError

__all__ = ["adaptive_band_integral", "rational_band_integral"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

# QUADPACK's 15-point Kronrod rule and its embedded 7-point Gauss rule on [-1, 1].
_XK = np.array(
    [
        0.991455371120812639206854697526329,
        0.949107912342758524526189684047851,
        0.864864423359769072789712788640926,
        0.741531185599394439863864773280788,
        0.586087235467691130294144845693013,
        0.405845151377397166906606412076961,
        0.207784955007898467600689403773245,
        0.000000000000000000000000000000000,
    ]
)
_WK = np.array(
    [
        0.022935322010529224963732008058970,
        0.063092092629978553290700663189204,
        0.104790010322250183839876322541518,
        0.140653259715525918745189590510238,
        0.169004726639267902826583426598550,
        0.190350578064785409913256402421014,
        0.204432940075298892414161999234649,
        0.209482141084727828012999174891714,
    ]
)
_WG = np.array(
    [
        0.129484966168869693270611432679082,
        0.279705391489276667901467771423780,
        0.381830050505118944950369775488975,
        0.417959183673469387755102040816327,
    ]
)
NODES = np.concatenate([-_XK[:-1], _XK[::-1]])  # 15 nodes, ascending
WEIGHTS_K = np.concatenate([_WK[:-1], _WK[::-1]])
WEIGHTS_G = np.zeros(15)
WEIGHTS_G[1::2] = np.concatenate([_WG[:-1], _WG[::-1]])


def rational_band_integral(
    poles: ComplexArray,
    residues: ComplexArray,
    direct: ComplexArray,
    omega_low: FloatArray,
    omega_high: FloatArray,
) -> FloatArray:
    """``int_{w1}^{w2} |D + sum_k R_k/(jw - p_k)|^2 dw`` exactly.

    Parameters
    ----------
    poles
        ``p_k`` (B, s), all with negative real part.
    residues
        ``R_k`` (B, p, s) for ``p`` outputs.
    direct
        ``D`` (B, p).
    omega_low, omega_high
        Band edges [rad/s], shape (nb,), ``0 <= w1 < w2``.

    Returns
    -------
    (B, nb, p) array of integrals.
    """
    w1 = np.asarray(omega_low, dtype=float)
    w2 = np.asarray(omega_high, dtype=float)
    alpha = -1j * poles  # (B, s): w-plane pole positions
    # L[b, band, k] = log(w2 - alpha_k) - log(w1 - alpha_k)
    log_span = np.log(w2[None, :, None] - alpha[:, None, :]) - np.log(
        w1[None, :, None] - alpha[:, None, :]
    )
    diff = alpha[:, :, None] - np.conj(alpha)[:, None, :]  # (B, s, s), never 0 for stable poles
    cross = (log_span[:, :, :, None] - np.conj(log_span)[:, :, None, :]) / diff[:, None]
    # sum_kl R_ok cross_kl conj(R_ol) as a stacked matrix product (faster than einsum here)
    quad = np.real((np.matmul(residues[:, None], cross) * np.conj(residues)[:, None]).sum(axis=-1))
    lin = 2.0 * np.real(
        np.conj(direct)[:, None, :]
        * (residues[:, None] * (-1j * log_span)[:, :, None, :]).sum(axis=-1)
    )
    const = (np.abs(direct) ** 2)[:, None, :] * (w2 - w1)[None, :, None]
    return np.asarray(const + lin + quad, dtype=float)


def adaptive_band_integral(
    fun: Callable[[FloatArray], FloatArray],
    bands: FloatArray,
    *,
    breakpoints: FloatArray | None = None,
    rtol: float = 1e-10,
    atol: float = 0.0,
    max_panels: int = 200_000,
) -> FloatArray:
    """Integrals of the non-negative functions ``fun`` over each band, adaptively.

    Parameters
    ----------
    fun
        Vectorised integrand: ``fun(x)`` with ``x`` shape (m,) returns (m, q).
    bands
        (nb, 2) array of ``[low, high]`` limits.
    breakpoints
        Points (e.g. resonance frequencies and their half-power points) at which initial
        panels start; those outside a band are ignored for it.
    rtol, atol
        Stop when every band and every integrand has ``sum |K15 - G7| <= rtol |I| + atol``,
        with the error budget shared among panels in proportion to their width.
    max_panels
        Give up (raise :class:`SolverError`) rather than return an unconverged value.

    Returns
    -------
    (nb, q) array.
    """
    bands = np.atleast_2d(np.asarray(bands, dtype=float))
    a, b, band_id = _initial_panels(bands, breakpoints)
    nb = bands.shape[0]
    width = bands[:, 1] - bands[:, 0]
    done: FloatArray | None = None
    total_panels = a.size
    while a.size:
        kron, err, mid = _kronrod_panels(fun, a, b)
        if done is None:
            done = np.zeros((nb, kron.shape[1]))
        estimate = done.copy()
        np.add.at(estimate, band_id, kron)
        budget = (rtol * np.abs(estimate) + atol)[band_id] * ((b - a) / width[band_id])[:, None]
        ok = np.all(err <= budget, axis=1)
        np.add.at(done, band_id[ok], kron[ok])
        bad = ~ok
        a, b, band_id, mid = a[bad], b[bad], band_id[bad], mid[bad]
        if a.size:
            total_panels += a.size
            if total_panels > max_panels:
                raise SolverError(
                    f"adaptive quadrature did not reach rtol={rtol:g} within {max_panels} panels"
                )
            a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
            band_id = np.concatenate([band_id, band_id])
    assert done is not None
    return done


def _initial_panels(
    bands: FloatArray, breakpoints: FloatArray | None
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.intp]]:
    """Panels ``[a, b]`` of every band (and the band of each): a few geometric panels per
    decade, so that the ``1/f^n`` trend is resolved from the start, split at the
    breakpoints inside the band."""
    extra = np.sort(np.asarray(breakpoints if breakpoints is not None else [], dtype=float))
    lows, highs, ids = [], [], []
    for i, (lo, hi) in enumerate(bands):
        inside = extra[(extra > lo) & (extra < hi)]
        n_geo = max(2, int(np.ceil(4 * np.log10(hi / lo)))) if lo > 0 else 2
        grid = np.geomspace(lo, hi, n_geo + 1) if lo > 0 else np.linspace(lo, hi, n_geo + 1)
        edges = np.unique(np.concatenate([grid, inside]))
        lows.append(edges[:-1])
        highs.append(edges[1:])
        ids.append(np.full(edges.size - 1, i))
    return np.concatenate(lows), np.concatenate(highs), np.concatenate(ids)


def _kronrod_panels(
    fun: Callable[[FloatArray], FloatArray], a: FloatArray, b: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Kronrod-15 integral (panels, q) of every panel, its error ``|K15 - G7|`` and the
    panel midpoints."""
    half = 0.5 * (b - a)
    mid = 0.5 * (a + b)
    x = (mid[:, None] + half[:, None] * NODES[None, :]).ravel()
    fx = np.asarray(fun(x), dtype=float)
    fx = fx.reshape(a.size, NODES.size, -1)
    if not np.all(np.isfinite(fx)):
        raise SolverError("the integrand is not finite in the band (undamped resonance?)")
    kron = half[:, None] * np.einsum("n,pnq->pq", WEIGHTS_K, fx)
    gauss = half[:, None] * np.einsum("n,pnq->pq", WEIGHTS_G, fx)
    return kron, np.abs(kron - gauss), mid
