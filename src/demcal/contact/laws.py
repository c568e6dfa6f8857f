"""Contact laws as pure scalar functions (stdlib ``math`` only, no numba).

The engine compiles these with ``numba.njit``; tests call them in plain Python against hand
calculations. Every formula follows ``shared/docs/physics.md`` (EDEM Hertz-Mindlin (no slip),
Tsuji et al. 1992 damping, Mindlin tangential stiffness, Ai et al. 2011 rolling models).
"""

import math

#: 2 * sqrt(5/6): prefactor of EDEM's damping law F_d = -2 sqrt(5/6) beta sqrt(S m*) v
DAMPING_PREFACTOR = 2.0 * math.sqrt(5.0 / 6.0)


def damping_ratio_from_restitution(restitution):
    """EDEM's beta = ln(e) / sqrt(ln(e)^2 + pi^2), <= 0 for 0 < e <= 1.

    >>> round(damping_ratio_from_restitution(0.5), 6)
    -0.215454
    """
    le = math.log(restitution)
    return le / math.sqrt(le * le + math.pi * math.pi)


def effective_modulus(E1, nu1, E2, nu2):
    """E* from 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (Pa).

    >>> round(effective_modulus(52e6, 0.25, 52e6, 0.25) / 1e6, 3)
    27.733
    """
    return 1.0 / ((1.0 - nu1 * nu1) / E1 + (1.0 - nu2 * nu2) / E2)


def effective_shear_modulus(G1, nu1, G2, nu2):
    """G* from 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2 (Pa; Mindlin, as LIGGGHTS/LAMMPS/DEM-Engine)."""
    return 1.0 / ((2.0 - nu1) / G1 + (2.0 - nu2) / G2)


def hertz_normal_force(E_star, R_star, overlap):
    """Elastic Hertz force F_n = 4/3 E* sqrt(R*) delta^1.5 (N); 0 for no overlap."""
    if overlap <= 0.0:
        return 0.0
    return (4.0 / 3.0) * E_star * math.sqrt(R_star * overlap) * overlap


def normal_stiffness(E_star, R_star, overlap):
    """Tangent normal stiffness S_n = 2 E* sqrt(R* delta) (N/m)."""
    return 2.0 * E_star * math.sqrt(R_star * overlap)


def tangential_stiffness(G_star, R_star, overlap):
    """Mindlin no-slip tangential stiffness S_t = 8 G* sqrt(R* delta) (N/m)."""
    return 8.0 * G_star * math.sqrt(R_star * overlap)


def damping_coefficient(beta, stiffness, m_star):
    """Viscous coefficient c = -2 sqrt(5/6) beta sqrt(S m*) >= 0 (N s/m)."""
    return -DAMPING_PREFACTOR * beta * math.sqrt(stiffness * m_star)


def rolling_stiffness_epsd(E_star, R_star, overlap, rolling_friction, rolling_radius):
    """EPSD (Ai et al. 2011, 3D) k_r = 2.25 k_n mu_r^2 R_r^2 with k_n = F_n/delta (N m/rad)."""
    k_n = (4.0 / 3.0) * E_star * math.sqrt(R_star * overlap)
    return 2.25 * k_n * rolling_friction * rolling_friction * rolling_radius * rolling_radius


def hertz_contact_time(E_star, R_star, m_star, impact_speed):
    """Duration of an elastic Hertz impact t_c = 2.9435 delta_max / V (s)."""
    return 2.9435 * hertz_max_overlap(E_star, R_star, m_star, impact_speed) / impact_speed


def hertz_max_overlap(E_star, R_star, m_star, impact_speed):
    """delta_max = (15 m* V^2 / (16 E* sqrt(R*)))^(2/5) (m)."""
    return (15.0 * m_star * impact_speed**2 / (16.0 * E_star * math.sqrt(R_star))) ** 0.4


# --------------------------------------------------------------------------- JKR (EDEM form)
# Hertz-Mindlin with JKR cohesion, physics.md §3: with surface energy gamma (J/m^2)
#   F(a)     = -4 sqrt(pi gamma E*) a^1.5 + 4 E* a^3 / (3 R*)
#   delta(a) = a^2 / R* - sqrt(4 pi gamma a / E*)
# the force acts down to the negative overlap delta_c where the contact breaks.


def jkr_contact_radius(E_star, R_star, gamma, overlap):
    """Contact radius a(delta) of the EDEM JKR law: the largest real root of
    (a^2 - R* delta)^2 = (4 pi gamma R*^2 / E*) a, by Ferrari's closed form (physics.md §3.3,
    with the corrected P = 0 branch) followed by one Newton step on delta(a) for round-off.

    >>> a0 = (4 * math.pi * 0.05 * 2e-3**2 / 1e7) ** (1 / 3)
    >>> abs(jkr_contact_radius(1e7, 2e-3, 0.05, 0.0) - a0) < 1e-15
    True
    """
    c0 = R_star * R_star * overlap * overlap
    c1 = -4.0 * math.pi * gamma * R_star * R_star / E_star
    c2 = -2.0 * R_star * overlap
    P = -c2 * c2 / 12.0 - c0
    Q = -c2 * c2 * c2 / 108.0 + c0 * c2 / 3.0 - c1 * c1 / 8.0
    if P == 0.0:
        s = -5.0 * c2 / 6.0 - math.copysign(abs(Q) ** (1.0 / 3.0), Q)
    else:
        disc = Q * Q / 4.0 + P * P * P / 27.0
        if disc >= 0.0:
            w = -Q / 2.0 + math.sqrt(disc)
            U = math.copysign(abs(w) ** (1.0 / 3.0), w)
            s = -5.0 * c2 / 6.0 + U - P / (3.0 * U)
        else:
            # three real roots: principal complex cube root, real part of s
            mod = math.sqrt(Q * Q / 4.0 - disc)  # |w| with w = -Q/2 + i sqrt(-disc)
            ang = math.atan2(math.sqrt(-disc), -Q / 2.0)
            r = mod ** (1.0 / 3.0)
            ur = r * math.cos(ang / 3.0)
            # real part of U - P/(3U) = U - P conj(U) / (3 |U|^2); the imaginary parts cancel
            s = -5.0 * c2 / 6.0 + ur - P * ur / (3.0 * r * r)
    omega = math.sqrt(c2 + 2.0 * s)
    lam = c1 / (2.0 * omega)
    a = 0.5 * (omega + math.sqrt(max(omega * omega - 4.0 * (c2 + s + lam), 0.0)))
    # one Newton step on delta(a) - overlap (convex on the stable branch)
    f = a * a / R_star - math.sqrt(4.0 * math.pi * gamma * a / E_star) - overlap
    df = 2.0 * a / R_star - 0.5 * math.sqrt(4.0 * math.pi * gamma / (E_star * a))
    if df > 0.0:
        a -= f / df
    return a


def jkr_normal_force(E_star, R_star, gamma, a):
    """JKR normal force (N, positive = repulsive) at contact radius ``a``."""
    return -4.0 * math.sqrt(math.pi * gamma * E_star) * a**1.5 + 4.0 * E_star * a**3 / (3.0 * R_star)


def jkr_critical_overlap(E_star, R_star, gamma):
    """The negative overlap delta_c (m) at which EDEM's JKR contact breaks (physics.md §3.1)."""
    a_c = (9.0 * math.pi * gamma * R_star * R_star / (2.0 * E_star) * (0.75 - 1.0 / math.sqrt(2.0))) ** (1.0 / 3.0)
    return a_c * a_c / R_star - math.sqrt(4.0 * math.pi * gamma * a_c / E_star)
