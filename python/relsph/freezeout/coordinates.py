"""Milne <-> Cartesian conversion of a freeze-out surface (exact, element by element).

With t = tau cosh(eta_s), z = tau sinh(eta_s), the orthonormal Milne tetrad is
e_tau = (cosh, 0, 0, sinh) and e_eta/tau = (sinh, 0, 0, cosh) in (t, x, y, z). Hence

- contravariant tetrad components (u, pi, the diffusion currents V_X) go to Cartesian with the boost L(eta_s):
  V^t = ch V^tau + sh V^eta^,  V^z = sh V^tau + ch V^eta^  (pi: L pi L^T);
- covariant components go with L(-eta_s): ds_t = ch ds_tau - sh ds_eta^, ds_z = -sh ds_tau +
  ch ds_eta^, where ds_eta^ = ds_eta / tau is the tetrad component of the coordinate ds_eta.

Scalars (T, mu, e, P, Pi) are unchanged, and so is every contraction u^mu ds_mu.
"""

from __future__ import annotations

import numpy as np

from relsph.freezeout.surface import (
    FreezeoutError,
    Surface,
    canonical_units,
    tensor_to_triangle,
)

__all__ = ["boost_matrices", "milne_to_cartesian", "cartesian_to_milne"]


def boost_matrices(rapidity: np.ndarray) -> np.ndarray:
    """N×4×4 longitudinal boosts L(rapidity) acting on (0, x, y, z) contravariant components."""
    r = np.asarray(rapidity, dtype=np.float64)
    out = np.zeros(r.shape + (4, 4))
    ch, sh = np.cosh(r), np.sinh(r)
    out[..., 0, 0] = ch
    out[..., 0, 3] = sh
    out[..., 3, 0] = sh
    out[..., 3, 3] = ch
    out[..., 1, 1] = 1.0
    out[..., 2, 2] = 1.0
    return out


def _transform(surface: Surface, rapidity: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """(u, tetrad dsigma, pi triangle, diffusion N×12 or None) boosted by ``rapidity``
    (contravariant L(r), covariant L(-r))."""
    L = boost_matrices(rapidity)
    Linv = boost_matrices(-rapidity)
    u = np.einsum("nab,nb->na", L, surface.u)
    ds = np.einsum("nab,nb->na", Linv, surface.tetrad_dsigma())
    pi = np.einsum("nac,ncd,nbd->nab", L, surface.shear_tensor(), L)
    V = None
    if surface.diffusion_current is not None:
        V = np.einsum("nab,nXb->nXa", L, surface.diffusion()).reshape(len(surface), 12)
    return u, ds, tensor_to_triangle(pi), V


def milne_to_cartesian(surface: Surface) -> Surface:
    """The same surface in Cartesian (t, x, y, z) components.

    A (3+1)D or (1+1)D Milne surface becomes a (3+1)D Cartesian one ((1+1)D: per unit transverse
    area, ds_x = ds_y = 0). A (2+1)D boost-invariant surface has no finite eta_s extent and is
    refused (sample eta_s slices first, or use the boost-invariant export directly).
    """
    if surface.coordinates == "cartesian":
        return surface
    if surface.boost_invariant:
        raise FreezeoutError(
            "a (2+1)D boost-invariant Milne surface has no Cartesian form (it is per unit eta_s)"
        )
    tau, eta = surface.position[:, 0], surface.position[:, 3]
    u, ds, pi, V = _transform(surface, eta)
    position = surface.position.copy()
    position[:, 0] = tau * np.cosh(eta)
    position[:, 3] = tau * np.sinh(eta)
    return surface.replace(coordinates="cartesian", dimension=3, position=position, u=u,
                           dsigma=ds, shear_stress=pi, diffusion_current=V,
                           units=canonical_units("cartesian"))


def cartesian_to_milne(surface: Surface) -> Surface:
    """The same surface in Milne components (tau, x, y, eta_s; tetrad u and pi; coordinate
    ds_eta). Only (3+1)D Cartesian surfaces inside the light cone (t > |z|) can be converted."""
    if surface.coordinates == "milne":
        return surface
    if surface.dimension != 3:
        raise FreezeoutError(
            f"a ({surface.dimension}+1)D Cartesian surface has no z axis and no Milne form"
        )
    t, z = surface.position[:, 0], surface.position[:, 3]
    outside = ~(t > np.abs(z))
    if outside.any():
        row = int(np.argmax(outside))
        raise FreezeoutError(f"element {row} (t = {t[row]}, z = {z[row]}) is outside the light "
                             "cone t > |z|: no Milne coordinates")
    tau = np.sqrt(t * t - z * z)
    eta = np.arctanh(z / t)
    u, ds, pi, V = _transform(surface, -eta)
    ds[:, 3] *= tau  # tetrad -> coordinate ds_eta
    position = surface.position.copy()
    position[:, 0] = tau
    position[:, 3] = eta
    return surface.replace(coordinates="milne", dimension=3, position=position, u=u, dsigma=ds,
                           shear_stress=pi, diffusion_current=V, units=canonical_units("milne"))
