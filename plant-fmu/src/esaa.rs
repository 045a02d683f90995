//! The ESAA plant of esaa-model behind the [`Model`] contract.

use crate::description::guid_as;
use crate::variables::{esaa_variables, index, vr, Variable, MAX_ACTUATORS};
use esaa_fmi_export::variables::{Array, Fmi, Structural};
use esaa_fmi_export::{Log, Model, ModelError};
use esaa_model::{Params, Plant, Snapshot, StepError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Name of the configuration file in the FMU's resources folder: `{"actuators": n}`.
pub const CONFIG_FILE: &str = "config.json";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub actuators: usize,
}

pub struct EsaaPlant {
    n: usize,
    /// The size it was instantiated with (its description's, and its GUID's).
    instantiated: usize,
    vars: Vec<Variable>,
    params: Params,
    inputs: Vec<f64>,
    /// Built from `params` when first needed; dropped whenever a parameter changes.
    plant: Option<Plant>,
}

/// The evolving part, as saved in an FMU state.
#[derive(Serialize, Deserialize)]
struct Saved {
    params: Params,
    inputs: Vec<f64>,
    plant: Option<Snapshot>,
}

impl EsaaPlant {
    pub fn new(n: usize) -> Result<Self, ModelError> {
        if !(1..=MAX_ACTUATORS).contains(&n) {
            return Err(ModelError::Error(format!(
                "actuators must be 1..={MAX_ACTUATORS}, got {n}"
            )));
        }
        Ok(Self {
            n,
            instantiated: n,
            vars: esaa_variables(n),
            params: Params {
                actuators: n,
                ..Params::default()
            },
            inputs: vec![0.0; n],
            plant: None,
        })
    }

    fn plant(&mut self) -> Result<&mut Plant, ModelError> {
        if self.plant.is_none() {
            let plant = Plant::new(self.params.clone())
                .map_err(|e| ModelError::Error(format!("parameter {}: {}", e.field, e.reason)))?;
            self.plant = Some(plant);
        }
        Ok(self.plant.as_mut().expect("built above"))
    }

    /// The real parameter at value reference `vr`, if it is one.
    fn real_param(vr: u32) -> Option<&'static esaa_model::Real> {
        esaa_model::REALS.get(vr.checked_sub(vr::REALS)? as usize)
    }
}

impl Model for EsaaPlant {
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        let n = match resources.map(|r| r.join(CONFIG_FILE)) {
            Some(file) if file.exists() => {
                let text = std::fs::read_to_string(&file)
                    .map_err(|e| ModelError::Error(format!("{}: {e}", file.display())))?;
                let config: Config = serde_json::from_str(&text)
                    .map_err(|e| ModelError::Error(format!("{}: {e}", file.display())))?;
                config.actuators
            }
            _ => Params::default().actuators,
        };
        Self::new(n)
    }

    const ARRAYS: &'static [Array] = crate::variables::ARRAYS;
    const STRUCTURAL: Option<Structural> = Some(crate::variables::STRUCTURAL);

    /// The parameters set so far stay; the forces start at 0, and the plant is built at
    /// initialisation.
    fn resize(&mut self, n: usize) -> Result<(), ModelError> {
        let params = Params {
            actuators: n,
            ..self.params.clone()
        };
        let instantiated = self.instantiated;
        *self = Self::new(n)?;
        self.params = params;
        self.instantiated = instantiated;
        Ok(())
    }

    fn guid(&self, fmi: Fmi) -> String {
        guid_as(self.instantiated, fmi)
    }

    fn variables(&self) -> &[Variable] {
        &self.vars
    }

    fn get_real(&mut self, r: u32) -> Result<f64, ModelError> {
        if let Some(p) = Self::real_param(r) {
            return Ok((p.get)(&self.params));
        }
        let n = self.n;
        if let Some(i) = index(r, vr::U, n) {
            return Ok(self.inputs[i]);
        }
        let plant = self.plant()?;
        Ok(match r {
            vr::Y => plant.y(),
            vr::Y_TRUE => plant.y_true(),
            _ => {
                if let Some(i) = index(r, vr::T, n) {
                    plant.temperatures()[i]
                } else if let Some(j) = index(r, vr::X, 2 * n) {
                    plant.positions()[j]
                } else if let Some(j) = index(r, vr::VEL, 2 * n) {
                    plant.velocities()[j]
                } else {
                    return Err(ModelError::unknown(r));
                }
            }
        })
    }

    fn set_real(&mut self, r: u32, value: f64) -> Result<(), ModelError> {
        if !value.is_finite() {
            let name = self
                .vars
                .iter()
                .find(|v| v.vr == r)
                .map(|v| v.name.as_str());
            return Err(ModelError::Error(format!(
                "{} = {value} is not finite",
                name.unwrap_or("?")
            )));
        }
        if let Some(i) = index(r, vr::U, self.n) {
            self.inputs[i] = value;
            return Ok(());
        }
        let before = self.params.clone();
        (Self::real_param(r)
            .ok_or_else(|| ModelError::unknown(r))?
            .set)(&mut self.params, value);
        // Refused where it is set: a value outside its range never reaches a step.
        if let Err(e) = self.params.validate() {
            self.params = before;
            return Err(ModelError::Error(format!("parameter {e}")));
        }
        self.plant = None;
        Ok(())
    }

    fn get_integer(&mut self, r: u32) -> Result<i32, ModelError> {
        match r {
            // The start values fit: the seed is set through this interface.
            vr::SEED => Ok(self.params.seed as i32),
            vr::ACTUATORS => Ok(self.n as i32),
            vr::SATURATIONS => Ok(self.plant()?.saturations().min(i32::MAX as u64) as i32),
            _ => Err(ModelError::unknown(r)),
        }
    }

    fn set_integer(&mut self, r: u32, value: i32) -> Result<(), ModelError> {
        if r != vr::SEED {
            return Err(ModelError::unknown(r));
        }
        if value < 0 {
            return Err(ModelError::Error(format!("seed must be >= 0, got {value}")));
        }
        self.params.seed = value as u64;
        self.plant = None;
        Ok(())
    }

    fn get_boolean(&mut self, r: u32) -> Result<bool, ModelError> {
        match r {
            vr::NOISE => Ok(self.params.noise),
            _ => Err(ModelError::unknown(r)),
        }
    }

    fn set_boolean(&mut self, r: u32, value: bool) -> Result<(), ModelError> {
        if r != vr::NOISE {
            return Err(ModelError::unknown(r));
        }
        self.params.noise = value;
        self.plant = None;
        Ok(())
    }

    fn initialize(&mut self, _log: &dyn Log) -> Result<(), ModelError> {
        self.plant().map(|_| ())
    }

    fn do_step(&mut self, h: f64) -> Result<(), ModelError> {
        let inputs = std::mem::take(&mut self.inputs);
        let result = self.plant().and_then(|p| {
            p.step(&inputs, h).map_err(|e| match e {
                // Refused before anything moved: a shorter step would be taken.
                StepError::TooLong { .. } => ModelError::Discard(e.to_string()),
                e => ModelError::Error(e.to_string()),
            })
        });
        self.inputs = inputs;
        result
    }

    fn elapsed(&self) -> f64 {
        self.plant.as_ref().map_or(0.0, Plant::time)
    }

    fn reset(&mut self) {
        *self = Self::new(self.instantiated).expect("n was valid at instantiation");
    }

    fn save(&self) -> Vec<u8> {
        let saved = Saved {
            params: self.params.clone(),
            inputs: self.inputs.clone(),
            plant: self.plant.as_ref().map(Plant::snapshot),
        };
        serde_json::to_vec(&saved).expect("plain data serialises")
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let saved: Saved = serde_json::from_slice(bytes)
            .map_err(|e| ModelError::Error(format!("not an esaa_plant state: {e}")))?;
        if saved.params.actuators != self.n || saved.inputs.len() != self.n {
            return Err(ModelError::Error(format!(
                "the state is of a plant with {} actuators, this one has {}",
                saved.params.actuators, self.n
            )));
        }
        let plant = match &saved.plant {
            Some(snapshot) => {
                let mut plant = Plant::new(saved.params.clone()).map_err(|e| {
                    ModelError::Error(format!("parameter {}: {}", e.field, e.reason))
                })?;
                plant
                    .restore(snapshot)
                    .map_err(|e| ModelError::Error(e.to_string()))?;
                Some(plant)
            }
            None => None,
        };
        self.params = saved.params;
        self.inputs = saved.inputs;
        self.plant = plant;
        Ok(())
    }
}
