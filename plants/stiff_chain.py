"""An external plant for esaa, not made by esaa's Rust code: the ESAA chain with stiffening
springs (stiff_chain_model.py) packaged as an FMI 2.0 Co-Simulation FMU by pythonfmu
(scripts/build-external-fmu.sh). Same signal names as the esaa plant FMU: inputs u[1..10] (cN),
outputs y (measured, noisy), y_true (cm), T[1..10]."""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from stiff_chain_model import Chain, register


class stiff_chain(Fmi2Slave):
    author = "esaa"
    description = "ESAA chain with stiffening springs (external test plant)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.chain = Chain()
        register(self, self.chain, Real, Integer, Boolean, Fmi2Causality, Fmi2Variability)

    def exit_initialization_mode(self):
        self.chain.start()

    def do_step(self, current_time, step_size):
        self.chain.step(step_size)
        return True
