"""The analytic temperature of a slab with a Robin face (the two-body test's reference):
theta(x, Fo) = sum_n C_n exp(-lambda_n^2 Fo) cos(lambda_n x / L), lambda_n tan lambda_n = Bi,
C_n = 4 sin lambda_n / (2 lambda_n + sin 2 lambda_n), x from the insulated face, and the
contact temperature of two semi-infinite bodies (the perfect-contact reference)."""

import math


def eigenvalues(biot: float, count: int = 200) -> list[float]:
    roots = []
    for n in range(1, count + 1):
        lo, hi = (n - 1) * math.pi + 1e-15, (n - 1) * math.pi + math.pi / 2 - 1e-15
        f = lambda l: l * math.sin(l) - biot * math.cos(l)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if f(lo) * f(mid) <= 0:
                hi = mid
            else:
                lo = mid
        roots.append(0.5 * (lo + hi))
    return roots


class RobinSlab:
    """Slab of thickness L [m], diffusivity alpha [m2/s], initially T0, Robin face (Bi) to T_inf."""

    def __init__(self, thickness, conductivity, diffusivity, conductance, initial, ambient):
        self.L, self.alpha, self.T0, self.Tinf = thickness, diffusivity, initial, ambient
        self.biot = conductance * thickness / conductivity
        self.lam = eigenvalues(self.biot)
        self.coef = [4 * math.sin(l) / (2 * l + math.sin(2 * l)) for l in self.lam]

    def temperature(self, distance_from_robin_face: float, time: float) -> float:
        x = self.L - distance_from_robin_face
        fo = self.alpha * time / self.L**2
        theta = sum(c * math.exp(-l * l * fo) * math.cos(l * x / self.L) for l, c in zip(self.lam, self.coef)
                    if l * l * fo < 700)
        return self.Tinf + (self.T0 - self.Tinf) * theta


def effusivity(conductivity, density, specific_heat):
    return math.sqrt(conductivity * density * specific_heat)


def contact_temperature(e1, t1, e2, t2):
    return (e1 * t1 + e2 * t2) / (e1 + e2)
