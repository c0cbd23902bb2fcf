"""Linear charge diffusion in a uniformly moving medium, solved in the lab frame by Fourier modes.

Background: uniform T, four-velocity u = gamma (1, v) along x, zero chemical potential. A small
charge perturbation dn (rest-frame density) with diffusion current V^mu (u_mu V^mu = 0, so
V^t = v V^x) obeys, to first order in dn,

    d_t (gamma dn + v V^x) + d_x (gamma v dn + V^x) = 0                      (charge)
    tau_V gamma (d_t + v d_x) V^x + V^x = kappa nabla^x (mu/T)               (relaxation)
    nabla^x = -d_x - u^x u^nu d_nu = -d_x - gamma^2 v (d_t + v d_x)

with d(mu/T) = dn/(chi T), so kappa nabla^x(mu/T) = D nabla^x dn, D = kappa/(chi T). Per Fourier
mode exp(ikx) this is a 2 x 2 linear system M d/dt (a, b) = R (a, b) for a = dn_k, b = V^x_k,
integrated exactly by the matrix exponential. ``first_order=True`` drops V^t and the u D(mu/T)
term (the form that is only right at rest), so a test can show it tells the two apart. At v = 0
both reduce to the telegraph equation tau_V d_t^2 n + d_t n = D d_x^2 n.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from scipy.linalg import expm

Array = npt.NDArray[np.float64]


def density(x: Array, t: float, v: float, D: float, tau_V: float, initial: Array, grid: Array,
            first_order: bool = False) -> Array:
    """dn(x, t) from dn(x, 0) = ``initial`` on the uniform periodic ``grid`` (fm) and V(x, 0) = 0.
    Units: fm and fm/c (D in fm, tau_V in fm/c)."""
    g = 1.0 / math.sqrt(1.0 - v * v)
    step = grid[1] - grid[0]
    modes = np.fft.fft(np.fft.ifftshift(initial))
    k = 2.0 * np.pi * np.fft.fftfreq(grid.size, d=step)
    evolved = np.zeros(grid.size, complex)
    for i, kk in enumerate(k):
        ik = 1j * kk
        if first_order:
            M = np.array([[g, 0.0], [0.0, tau_V * g]], complex)
            R = np.array([[-ik * g * v, -ik], [-D * ik, -ik * v * tau_V * g - 1.0]], complex)
        else:
            M = np.array([[g, v], [D * g * g * v, tau_V * g]], complex)
            R = np.array([[-ik * g * v, -ik], [-D * ik * g * g, -ik * v * tau_V * g - 1.0]], complex)
        evolved[i] = (expm(np.linalg.solve(M, R) * t) @ np.array([modes[i], 0.0]))[0]
    return np.asarray(np.interp(x, grid, np.fft.fftshift(np.fft.ifft(evolved).real)))
