"""The ESAA chain with stiffening springs, F = k (d + kappa d^3) on every link, integrated by
RK4 in plain Python: the model of the external test plants stiff_chain.py (FMI 2.0, pythonfmu)
and stiff_chain3.py (FMI 3.0, pythonfmu3), which only wrap it."""

import math
import random

N = 10
# Its real parameters, set by name on the instance.
PARAMETERS = ["k1", "k2", "c1", "c2", "m", "kappa", "W", "a", "b"]


class Chain:
    def __init__(self):
        self.k1, self.k2, self.c1, self.c2, self.m = 4.0, 0.343, 0.318, 0.053, 2.94e-3
        self.kappa = 0.5  # 1/cm^2: the spring force grows by half at 1 cm of stretch
        self.W, self.a, self.b = 0.01, 0.1, 1.0
        self.seed, self.noise = 1, True
        self.y = self.y_true = 0.0
        self.x = [0.0] * (4 * N)
        self.u = [0.0] * N
        self.temps = [0.0] * N
        self.rng = None

    def start(self):
        self.rng = random.Random(self.seed)
        self._measure()

    def _forces(self, pos, vel, u):
        """Force on each of the 2N masses: links wall-1, (1,2) internal, (2,3) external, ..."""
        f = [0.0] * (2 * N)
        for j in range(2 * N):
            prev_x = pos[j - 1] if j > 0 else 0.0
            prev_v = vel[j - 1] if j > 0 else 0.0
            internal = j % 2 == 1  # the link to mass j from mass j-1 inside one actuator
            k, c = (self.k2, self.c2) if internal else (self.k1, self.c1)
            d, dv = pos[j] - prev_x, vel[j] - prev_v
            link = k * (d + self.kappa * d ** 3) + c * dv
            f[j] -= link
            if j > 0:
                f[j - 1] += link
        for i in range(N):
            f[2 * i] -= u[i]
            f[2 * i + 1] += u[i]
        return f

    def _deriv(self, s, u):
        pos, vel = s[:2 * N], s[2 * N:]
        f = self._forces(pos, vel, u)
        return vel + [fj / self.m for fj in f]

    def _measure(self):
        self.y_true = self.x[2 * N - 1]
        noise = self.rng.gauss(0.0, math.sqrt(self.W)) if self.noise and self.W > 0 else 0.0
        self.y = self.y_true + noise

    def step(self, step_size):
        u = list(self.u)
        sub = 4
        h = step_size / sub
        s = self.x
        for _ in range(sub):
            k1 = self._deriv(s, u)
            k2 = self._deriv([a + h / 2 * b for a, b in zip(s, k1)], u)
            k3 = self._deriv([a + h / 2 * b for a, b in zip(s, k2)], u)
            k4 = self._deriv([a + h * b for a, b in zip(s, k3)], u)
            s = [a + h / 6 * (p + 2 * q + 2 * r + w) for a, p, q, r, w in zip(s, k1, k2, k3, k4)]
        self.x = s
        decay = math.exp(-self.a * step_size)
        for i in range(N):
            steady = self.b * u[i] ** 2 / self.a
            self.temps[i] = steady + (self.temps[i] - steady) * decay
        self._measure()


def register(slave, chain, real, integer, boolean, causality, variability):
    """Registers `chain`'s variables on a pythonfmu or pythonfmu3 `slave`, given that library's
    Real (Float64), Integer (Int32) and Boolean types and its causality and variability enums:
    the parameters, then u[1..N] (inputs), y, y_true and T[1..N] (outputs), in that order."""
    c = chain
    fixed = dict(causality=causality.parameter, variability=variability.fixed)
    for name in PARAMETERS:
        slave.register_variable(real(name, getter=lambda n=name: getattr(c, n),
                                     setter=lambda v, n=name: setattr(c, n, v), **fixed))
    slave.register_variable(integer("seed", getter=lambda: c.seed,
                                    setter=lambda v: setattr(c, "seed", v), **fixed))
    slave.register_variable(boolean("noise", getter=lambda: c.noise,
                                    setter=lambda v: setattr(c, "noise", v), **fixed))
    for i in range(1, N + 1):
        slave.register_variable(real(f"u[{i}]", causality=causality.input, start=0.0,
                                     getter=lambda i=i: c.u[i - 1],
                                     setter=lambda v, i=i: c.u.__setitem__(i - 1, v)))
    slave.register_variable(real("y", causality=causality.output, getter=lambda: c.y))
    slave.register_variable(real("y_true", causality=causality.output, getter=lambda: c.y_true))
    for i in range(1, N + 1):
        slave.register_variable(real(f"T[{i}]", causality=causality.output,
                                     getter=lambda i=i: c.temps[i - 1]))
