//! The in-process ends of the loop: the esaa-model plant and the esaa-controller tick.

use crate::contract::{ControllerLink, Failure, PlantLink, Reply, Sample};
use esaa_controller::Controller;

/// The model's plant stepper as the loop's [`PlantLink`].
pub struct ModelPlant(pub esaa_model::Plant);

impl PlantLink for ModelPlant {
    fn actuators(&self) -> usize {
        self.0.params().actuators
    }

    fn sample(&mut self, out: &mut Sample) -> Result<(), Failure> {
        out.y = self.0.y();
        out.y_true = self.0.y_true();
        out.temperatures.copy_from_slice(self.0.temperatures());
        Ok(())
    }

    fn step(&mut self, _t: f64, h: f64, u: &[f64]) -> Result<(), Failure> {
        self.0.step(u, h).map_err(|e| Failure::Plant(e.to_string()))
    }
}

/// The controller called directly, in this process: it ticks when the answer is asked for.
pub struct InProcess {
    controller: Controller,
    asked: (u64, f64),
}

impl InProcess {
    pub fn new(controller: Controller) -> Self {
        Self {
            controller,
            asked: (0, f64::NAN),
        }
    }
}

impl ControllerLink for InProcess {
    fn ask(&mut self, k: u64, _t: f64, y: f64) -> Result<(), Failure> {
        self.asked = (k, y);
        Ok(())
    }

    fn answer(&mut self, reply: &mut Reply) -> Result<(), Failure> {
        let (k, y) = self.asked;
        let c = self
            .controller
            .tick(k, y)
            .map_err(|e| Failure::Failed(e.to_string()))?;
        reply.u.copy_from_slice(c.u);
        reply.active.copy_from_slice(c.active);
        reply.y_hat = c.y_hat;
        reply.y_ref = c.y_ref;
        Ok(())
    }
}
